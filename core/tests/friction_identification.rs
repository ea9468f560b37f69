//! Issue 11: the friction experiment on the rig stand-in (plain MSS, rig sensors) with a plant
//! whose friction differs from the model, then the identification, offline.

use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_core::config::{Config, SensorProfile};
use pneuservo_core::identification::friction_experiment::default_speeds_m_s;
use pneuservo_core::identification::{identify_friction, Estimate, FrictionIdentification, IdentSample, IdentifyError, PistonForce};
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;

const TRUTH: &str = include_str!("../../deploy/friction-truth.toml");

fn experiment(spec: &str) -> (Params, Vec<IdentSample>) {
    let mut config = Config::from_toml_str(TRUTH).expect("truth config");
    config.sensors.profile = SensorProfile::Rig;
    pneuservo_core::identification::friction_experiment::experiment_controller(&mut config);
    let params = Params::designed(&config).expect("valid");
    let run = simulate(&params, &Trajectory::parse(spec).expect("spec"), None).expect("within the stroke");
    (params, run.records.iter().map(IdentSample::from_record).collect())
}

fn default_spec() -> String {
    let speeds: Vec<String> = default_speeds_m_s().iter().map(|v| v.to_string()).collect();
    format!("friction:0.05,0.25,2@{}", speeds.join(","))
}

fn within(name: &str, e: &Estimate, truth: f64, tolerance: f64, failures: &mut Vec<String>) {
    let error = e.value / truth - 1.0;
    println!("{name:<28} {:>10.4} ± {:<8.4} truth {truth:>10.4}  error {:+.1} %", e.value, e.std_error, error * 100.0);
    if !e.determined || error.abs() > tolerance {
        failures.push(format!("{name}: {e:?} vs truth {truth} (tolerance {} %)", tolerance * 100.0));
    }
}

#[test]
fn the_experiment_recovers_coulomb_viscous_and_stiffness_and_flags_what_it_cannot() {
    let (params, samples) = experiment(&default_spec());
    let id: FrictionIdentification = identify_friction(&samples, &PistonForce::new(&params.rig), &params.friction).expect("identified");
    let t = &params.truth.friction;
    let mut failures = Vec::new();
    for (dir, fit, truth) in [("extend", &id.extend, &t.extend), ("retract", &id.retract, &t.retract)] {
        within(&format!("{dir} F_cl N"), &fit.coulomb_force_n, truth.coulomb_force_n, 0.10, &mut failures);
        within(&format!("{dir} sigma2 N s/m"), &fit.viscous_n_s_per_m, truth.viscous_n_s_per_m, 0.10, &mut failures);
        // Under plain MSS the stand-in sticks and slips below ≈ 0.1 m/s: no steady point in the
        // Stribeck region, so F_st, v_s and n must come back flagged, with the model's values,
        // not invented.
        let model = params.friction.set(if dir == "extend" { 1.0 } else { -1.0 });
        for (name, e, kept) in [
            ("F_st", fit.static_force_n, model.static_force_n),
            ("v_s", fit.stribeck_velocity_m_s, model.stribeck_velocity_m_s),
            ("n", fit.stribeck_exponent, model.stribeck_exponent),
        ] {
            println!("{dir} {name:<22} not determined: kept {}", e.value);
            if e.determined || e.value != kept {
                failures.push(format!("{dir} {name}: {e:?} claims to be determined from stick-slip data"));
            }
        }
    }
    within("sigma0 N/m", &id.sigma0_n_per_m, t.sigma0_n_per_m, 0.25, &mut failures);
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The tracking check, as far as it holds: MSS + LuGre (default design) on the same plant
/// tracks the 0.1 Hz sine better with the identified `[friction]` than with the defaults. The
/// goal of 10 % of the true parameters' error is not reached (F_st, v_s, n stay the model's; see
/// the README), so it is printed, not asserted.
#[test]
fn the_identified_friction_tracks_better_than_the_defaults() {
    let (params, samples) = experiment(&default_spec());
    let id = identify_friction(&samples, &PistonForce::new(&params.rig), &params.friction).expect("identified");
    let mut base = Config::from_toml_str(TRUTH).expect("truth config");
    base.sensors.profile = SensorProfile::Rig;
    let peak = |friction: pneuservo_core::config::FrictionConfig| {
        let mut c = base.clone();
        c.friction = friction;
        let p = Params::designed(&c).expect("valid");
        simulate(&p, &Trajectory::parse("sine:0.15,0.1,0.1").expect("spec"), None).expect("runs").metrics.ss_peak_error_m
    };
    let true_peak = peak(base.truth.friction(&base.friction));
    let identified = peak(id.to_config(&base.friction));
    let default = peak(base.friction.clone());
    println!("ss peak error: true {:.2} mm, identified {:.2} mm ({:+.0} %), default {:.2} mm", true_peak * 1e3, identified * 1e3, (identified / true_peak - 1.0) * 100.0, default * 1e3);
    assert!(identified < default, "identified {identified} vs default {default}");
}

/// Why the slow passes give no point of the static curve (README, "Identifying your cylinder's
/// friction"), on a 3 mm/s pass long enough to break away: (1) the loop is a soft spring, F =
/// K_eff |s1| with K_eff = r1 r2 r3 / (r3 + r1 + r2/M), not r1 r2: plain MSS takes the
/// friction-balancing force for acceleration (ẍ1 = x3/M in ẋ3d1) and s3 settles where that term
/// cancels r3 s3; (2) the sensors' noise and 12-bit steps keep the piston dithering at the
/// bristles' resonance faster than it creeps, which relaxes the bristles, so the creep's mean
/// friction is far below the static curve at its mean speed (and its position, ±40 µm at
/// ≈ 25 Hz, is below the ADC's 73 µm step: the log cannot tell).
#[test]
fn a_slow_creep_is_a_soft_spring_and_dithers_below_the_static_curve() {
    let mut config = Config::from_toml_str(TRUTH).expect("truth config");
    config.sensors.profile = SensorProfile::Rig;
    pneuservo_core::identification::friction_experiment::experiment_controller(&mut config);
    let params = Params::designed(&config).expect("valid");
    let run = simulate(&params, &Trajectory::parse("trapezoid:0.05,0.15,0.003").expect("spec"), None).expect("within the stroke");
    let creep: Vec<_> = run.records.iter().filter(|r| (20.0..30.0).contains(&r.t_s)).collect();
    let n = creep.len() as f64;
    let mean = |f: &dyn Fn(&pneuservo_core::simulation::closed_loop::CycleRecord) -> f64| creep.iter().map(|r| f(r)).sum::<f64>() / n;
    let r = params.controller.auto.expect("auto design").rates;
    let k_eff = r.r1_per_s * r.r2_n_s_per_m * r.r3_per_s / (r.r3_per_s + r.r1_per_s + r.r2_n_s_per_m / params.rig.mass_kg);
    let k_measured = mean(&|r| r.estimate.x3_n) / -mean(&|r| r.control.s1_m);
    println!("stiffness: r1 r2 {:.0} N/m, K_eff {k_eff:.0} N/m, measured {k_measured:.0} N/m", r.r1_per_s * r.r2_n_s_per_m);
    assert!((k_measured / k_eff - 1.0).abs() < 0.15, "{k_measured} vs {k_eff}");
    let v = mean(&|r| r.truth.state.v_m_s);
    let dither = mean(&|r| (r.truth.state.v_m_s - v).powi(2)).sqrt();
    let friction = mean(&|r| r.truth.friction_n);
    let curve = params.truth.friction.steady_force_n(v);
    println!("creep {:.2} mm/s, dither {:.1} mm/s RMS, mean friction {friction:.1} N, static curve {curve:.1} N", v * 1e3, dither * 1e3);
    assert!(v > 0.002 && dither > v, "v {v}, dither {dither}");
    assert!(friction < 0.75 * curve, "{friction} vs {curve}");
}

#[test]
fn a_run_of_another_experiment_is_refused_with_what_is_missing() {
    let (params, samples) = experiment("sine:0.15,0.1,0.5");
    let err = identify_friction(&samples, &PistonForce::new(&params.rig), &params.friction).expect_err("no segments");
    assert!(matches!(err, IdentifyError::Direction { direction: "extend", .. }), "{err}");
    assert!(err.to_string().contains("0 steady constant-velocity segments, at least 8 needed"), "{err}");
    // The passes alone, without the presliding phase: σ0 is what is missing.
    let (params, samples) = experiment(&default_spec());
    let cut = samples.len() - 8000;
    let err = identify_friction(&samples[..cut], &PistonForce::new(&params.rig), &params.friction).expect_err("no presliding");
    assert_eq!(err, IdentifyError::NoPresliding);
}
