//! Offline: the friction experiment on the rig stand-in with the truth, then the fit.
use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_core::config::Config;
use pneuservo_core::identification::friction_experiment::default_speeds_m_s;
use pneuservo_core::identification::{identify_friction, IdentSample, PistonForce};
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;

fn main() {
    let toml = std::fs::read_to_string(std::env::args().nth(1).expect("config")).expect("read");
    let config = Config::from_toml_str(&toml).expect("config");
    let params = Params::designed(&config).expect("params");
    let speeds: Vec<String> = default_speeds_m_s().iter().map(|v| v.to_string()).collect();
    let spec = std::env::args().nth(2).unwrap_or(format!("friction:0.05,0.25,2@{}", speeds.join(",")));
    let t = Trajectory::parse(&spec).expect("spec");
    let start = std::time::Instant::now();
    let run = simulate(&params, &t, None).expect("run");
    eprintln!("{} cycles in {:?}", run.records.len(), start.elapsed());
    let samples: Vec<IdentSample> = run.records.iter().map(IdentSample::from_record).collect();
    let piston = PistonForce::new(&params.rig);
    for p in pneuservo_core::identification::segments::friction_points(&samples, &piston) {
        let truth = params.truth.friction.steady_force_n(p.velocity_m_s);
        println!("v {:+.5} F {:+8.3} ±{:.3} truth {:+8.3} a {:+.4} wob {:.1}um n {}", p.velocity_m_s, p.friction_n, p.friction_std_error_n, truth, p.acceleration_m_s2, p.position_wobble_m * 1e6, p.samples);
    }
    let runs = pneuservo_core::identification::presliding::presliding_runs(&samples);
    println!("presliding runs {runs:?}");
    for (a, b) in runs.iter().take(1) {
        for k in (*a..*b).step_by(50) { let s = &samples[k]; println!("P {:.3} x {:.6} xr {:.6} F {:.3}", s.t_s, s.x_m, s.x_ref_m, piston.net_force_n(s)); }
    }
    match identify_friction(&samples, &piston, &params.friction) {
        Ok(id) => println!("{:#?}\nsigma0 {:?}", (id.extend, id.retract), id.sigma0_n_per_m),
        Err(e) => println!("error: {e}"),
    }
}
