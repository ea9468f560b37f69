//! A clock master killed and started again, as systemd does with `Restart=on-failure` (the
//! services started one by one, no launcher): a new `pneuservo trajectory` must reach every
//! follower, not be dropped as an old generation, and the set must follow it at once.

use std::process::Command;
use std::time::{Duration, Instant};

use pneuservo_core::config::Config;
use pneuservo_core::config::params::Params;
use pneuservo_interfaces::topics::{CONTROLLER_TRACE, LOGGER_BUFFER, PLANT_TRUTH};
use pneuservo_interfaces::Role;
use pneuservo_process_tests::{bin_dir, domain, temp_dir, with_watchdog, Harness};

const WATCHDOG: Duration = Duration::from_secs(120);

/// `pneuservo trajectory SPEC` in `domain`: (exit ok, stdout, stderr).
fn trajectory(domain: &str, spec: &str) -> (bool, String, String) {
    let out = Command::new(bin_dir().join("pneuservo")).args(["trajectory", "--domain", domain, spec]).output().expect("run pneuservo trajectory");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// The number after `word` in `text` ("generation 2", "cycle 0").
fn number_after(text: &str, word: &str) -> u64 {
    let rest = text.split(word).nth(1).unwrap_or_else(|| panic!("no `{word}` in {text:?}"));
    rest.trim_start().split(|c: char| !c.is_ascii_digit()).next().and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("no number after `{word}` in {text:?}"))
}

#[test]
fn after_a_clock_master_restart_every_stage_follows_a_new_trajectory() {
    with_watchdog(WATCHDOG, || {
        let toml = "[controller]\nkind = \"lugre\"\n";
        let params = Params::designed(&Config::from_toml_str(toml).expect("config")).expect("params");
        let dir = temp_dir("clock-restart");
        let d = domain("clock-restart");
        let mut h = Harness::new(&d, &dir, toml);
        for role in [Role::Estimator, Role::Observer, Role::Controller, Role::Plant] {
            h.spawn(role, &[]);
        }
        h.wait_ready(&[Role::Estimator, Role::Observer, Role::Controller, Role::Plant], Duration::from_secs(30));
        let (ok, out, err) = trajectory(&d, "sine:0.15,0.05,0.5");
        assert!(ok, "the first trajectory: {out}{err}");
        assert!(out.contains("taken by plant, estimator, observer, controller"), "{out}");
        std::thread::sleep(Duration::from_millis(1500));

        // The clock master dies (a board error on a rig) and comes back.
        h.signal(Role::Plant, libc::SIGKILL);
        let killed = h.finish(Role::Plant, Duration::from_secs(5));
        assert!(!killed.status.success());
        h.spawn(Role::Plant, &[]);
        h.wait_ready(&[Role::Plant], Duration::from_secs(30));
        let traces = h.ports.subscriber(&CONTROLLER_TRACE, LOGGER_BUFFER).expect("trace subscriber");
        let truths = h.ports.subscriber(&PLANT_TRUTH, LOGGER_BUFFER).expect("truth subscriber");

        let (ok, out, err) = trajectory(&d, "step:0.05");
        assert!(ok, "every follower must take the new trajectory: {out}{err}");
        assert!(out.contains("taken by plant, estimator, observer, controller"), "every follower confirms: {out}");
        let generation = number_after(&out, "generation");
        assert!(generation >= 2, "the generation must pass the one in force (1): {out}");
        let start_seq = number_after(&out, "starts at cycle");
        assert_eq!(start_seq, 0, "a restarted clock master starts from cycle 0: {out}");

        // Within 100 ms of its start the controller commands from the new reference, and from
        // then on from nothing else.
        std::thread::sleep(Duration::from_millis(1500));
        let within = start_seq + Duration::from_millis(100).as_nanos().div_ceil(u128::from(params.period.ns)) as u64;
        let mut followed = Vec::new();
        while let Ok(Some(t)) = traces.receive() {
            followed.push((t.header.seq, t.x1d_m, u64::from(t.trajectory_generation)));
        }
        assert!(followed.iter().any(|&(k, _, _)| k <= within), "no command within 100 ms of the start: {:?}", followed.first());
        let stale: Vec<&(u64, f64, u64)> = followed.iter().filter(|&&(_, x, g)| x != 0.05 || g != generation).collect();
        assert!(stale.is_empty(), "{} of {} cycles after the restart ran another reference, e.g. {:?}", stale.len(), followed.len(), stale.first());
        // And the piston went there.
        let mut last_x = None;
        while let Ok(Some(t)) = truths.receive() {
            last_x = Some(t.x_m);
        }
        let x = last_x.expect("the restarted plant cycles");
        assert!((x - 0.05).abs() < 0.005, "the piston is at {x} m, not at the new 0.05 m");

        // A follower that is gone is named, and the command fails.
        let observer = h.finish(Role::Observer, Duration::from_secs(1));
        assert!(observer.status.success(), "observer {}", observer.status);
        let (ok, out, err) = trajectory(&d, "step:0.1");
        assert!(!ok, "a trajectory the observer never took must fail: {out}");
        assert!(err.contains("observer: no answer") && err.contains("taken by: plant, estimator, controller"), "{err}");

        let statuses = h.stop(&[Role::Plant, Role::Controller, Role::Estimator]);
        for (role, status) in statuses {
            assert!(status.success(), "{} {status}", role.name());
        }
        let started = Instant::now();
        while !pneuservo_process_tests::leftovers(&d).is_empty() && started.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = std::fs::remove_dir_all(&dir);
    });
}
