use super::*;
use crate::config::{ControllerKind, GainProfile, SafeState};

fn sets(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

fn designed(config: &Config) -> Params {
    Params::designed(config).expect("valid")
}

#[test]
fn controller_observer_and_safety_keys_are_live_the_rest_needs_a_restart() {
    for key in ["controller.kind", "controller.profile", "controller.auto_force_ratio", "controller.u_limit_v", "observer.tau_z_per_s", "safety.max_missed_cycles", "safety.safe_state"] {
        assert_eq!(classify(key), Ok(()), "{key}");
    }
    for (key, why) in [("rig.mass_kg", "geometry"), ("timing.period_us", "period"), ("daq.backend", "board"), ("sensors.profile", "sensors"), ("truth.rig.mass_kg", "simulated plant"), ("estimator.kind", "estimator"), ("controller", "not a live key")] {
        let r = classify(key).expect_err(key);
        assert_eq!(r.key, key);
        assert!(r.reason.contains("needs a restart") && r.reason.contains(why) && r.reason.contains("controller.*"), "{r}");
    }
}

#[test]
fn a_layer_refuses_every_bad_key_by_name_and_keeps_the_good_ones() {
    let c = Config::default();
    let layer = layer_of(&c, &sets(&["observer.tau_z_per_s=20", "controller.kind=mss"])).expect("live keys");
    let (config, params) = check(&c, &Params::new(&c).expect("valid"), &layer).expect("valid");
    assert_eq!((config.observer.tau_z_per_s, config.controller.kind), (Some(20.0), ControllerKind::Mss));
    assert_eq!(params.tau_z_per_s, 20.0);
    let refused = layer_of(&c, &sets(&["rig.mass_kg=1", "controller.kindd=mss", "controller.kind=pid", "timing.period_us=1000", "nokey"])).expect_err("all bad");
    let keys: Vec<&str> = refused.iter().map(|r| r.key.as_str()).collect();
    assert_eq!(keys, ["rig.mass_kg", "controller.kindd", "controller.kind", "timing.period_us", "nokey"]);
    assert!(refused[1].reason.contains("unknown key"), "{}", refused[1]);
    assert!(refused[2].reason.contains("`mss`"), "says what is allowed: {}", refused[2]);
}

#[test]
fn a_bad_value_is_refused_with_the_key_and_what_is_allowed() {
    let c = Config::default();
    let p = Params::new(&c).expect("valid");
    let layer = layer_of(&c, &sets(&["controller.u_limit_v=7"])).expect("the type is right");
    let r = check(&c, &p, &layer).expect_err("out of range");
    assert_eq!(r.key, "controller.u_limit_v");
    assert!(r.reason.contains("= 7") && r.reason.contains("2.5"), "{r}");
    let layer = layer_of(&c, &sets(&["observer.tau_z_per_s=-1"])).expect("the type is right");
    assert_eq!(check(&c, &p, &layer).expect_err("negative").key, "observer.tau_z_per_s");
}

#[test]
fn a_profile_change_that_changes_the_estimator_needs_a_restart() {
    // The rig stand-in: auto runs the Kalman filter, tuned the paper's differentiator.
    let c = Config::from_toml_str("[sensors]\nprofile = \"rig\"\n").expect("valid");
    let p = Params::new(&c).expect("valid");
    let layer = layer_of(&c, &sets(&["controller.profile=tuned"])).expect("a live key");
    let r = check(&c, &p, &layer).expect_err("estimator changes");
    assert!(r.reason.contains("estimator") && r.reason.contains("restart"), "{r}");
    // With the estimator pinned (its filter, and whether it estimates the mass) the same change is live.
    let c = Config::from_toml_str("[sensors]\nprofile = \"rig\"\n[estimator]\nkind = \"kalman\"\nkalman_friction_model = false\n[controller]\nadapt_mass = false\n").expect("valid");
    let layer = layer_of(&c, &sets(&["controller.profile=tuned"])).expect("a live key");
    let p = Params::new(&c).expect("valid");
    let (config, _) = check(&c, &p, &layer).map_err(|r| r.to_string()).expect("live");
    assert_eq!(config.controller.profile, GainProfile::Tuned);
}

#[test]
fn a_document_round_trips_and_applies_with_its_design() {
    let c = Config::default();
    let p = designed(&c);
    let layer = layer_of(&c, &sets(&["controller.auto_force_ratio=6", "safety.safe_state=venting"])).expect("live");
    let (next, validated) = check(&c, &p, &layer).expect("valid");
    let design = designed(&next).design();
    assert_eq!(Params::new(&next).expect("valid"), validated);
    let doc = ChangeDocument { layer, design };
    let text = doc.to_toml_string();
    assert!(text.len() < 4096, "fits a sample: {} bytes", text.len());
    let read = ChangeDocument::from_toml_str(&text).expect("parses");
    assert_eq!(read, doc);
    assert_eq!(read.keys(), ["controller.auto_force_ratio", "safety.safe_state"]);
    let (config, params) = apply(&c, &p, &read).expect("valid");
    assert_eq!(config, next);
    assert_eq!(params, designed(&next), "the shipped design is the one a process would resolve");
    assert_eq!(params.safety.safe_state, SafeState::Venting);
}

#[test]
fn the_config_at_a_cycle_replays_the_changes_in_force() {
    let first = Config::default();
    let l1 = layer_of(&first, &sets(&["observer.tau_z_per_s=20"])).expect("live");
    let l2 = layer_of(&first, &sets(&["controller.kind=mss"])).expect("live");
    let l3 = layer_of(&first, &sets(&["observer.tau_z_per_s=30"])).expect("live");
    let changes = [
        LoggedChange { generation: 1, start_seq: 100, layer: &l1 },
        LoggedChange { generation: 2, start_seq: 200, layer: &l2 },
        // Logged again (a late subscriber's history): counts once.
        LoggedChange { generation: 2, start_seq: 200, layer: &l2 },
        // Not newer than generation 2: ignored, as the services ignore it.
        LoggedChange { generation: 2, start_seq: 300, layer: &l3 },
    ];
    assert_eq!(config_at(&first, &changes, 99).expect("replays"), first);
    let at_100 = config_at(&first, &changes, 100).expect("replays");
    assert_eq!((at_100.observer.tau_z_per_s, at_100.controller.kind), (Some(20.0), ControllerKind::Lugre));
    let at_200 = config_at(&first, &changes, 5000).expect("replays");
    assert_eq!((at_200.observer.tau_z_per_s, at_200.controller.kind), (Some(20.0), ControllerKind::Mss));
    let mut expected = first.clone();
    expected.observer.tau_z_per_s = Some(20.0);
    expected.controller.kind = ControllerKind::Mss;
    assert_eq!(at_200, expected, "nothing else changed");
}
