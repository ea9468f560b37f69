//! Offline: the whole friction identification cycle on the rig stand-in (stage 1, its fit,
//! stage 2 with that friction in the model, the joint fit), for a truth config and noise seeds.
//! `cargo run --release -p pneuservo-core --example identify_sim -- deploy/friction-truth.toml 1 6`
use pneuservo_core::config::{Config, SensorProfile};
use pneuservo_core::identification::cycle::{run_cycle_offline, CycleReport};

fn main() {
    let mut args = std::env::args().skip(1);
    let toml = std::fs::read_to_string(args.next().expect("truth config")).expect("read");
    let first: u64 = args.next().map_or(1, |s| s.parse().expect("seed"));
    let count: u64 = args.next().map_or(1, |s| s.parse().expect("count"));
    for seed in first..first + count {
        let mut config = Config::from_toml_str(&toml).expect("config");
        config.sensors.profile = SensorProfile::Rig;
        config.sensors.seed = seed;
        let start = std::time::Instant::now();
        match run_cycle_offline(&config) {
            Ok(CycleReport { identification: id, stage1, .. }) => {
                let t = config.truth.friction(&config.friction);
                println!("seed {seed}: {:.1} s wall; stage 1 F_st {:.2}/{:.2}", start.elapsed().as_secs_f64(), stage1.extend.static_force_n.value, stage1.retract.static_force_n.value);
                for (dir, f, tr) in [("ext", &id.extend, &t.extend), ("ret", &id.retract, &t.retract)] {
                    let e = |v: f64, truth: f64| format!("{:+6.1}%", (v / truth - 1.0) * 100.0);
                    println!(
                        "  {dir} F_st {} F_cl {} v_s {} n {} s2 {}  ({} pts+tests, chi2 {:.2})",
                        e(f.static_force_n.value, tr.static_force_n),
                        e(f.coulomb_force_n.value, tr.coulomb_force_n),
                        e(f.stribeck_velocity_m_s.value, tr.stribeck_velocity_m_s),
                        e(f.stribeck_exponent.value, tr.stribeck_exponent),
                        e(f.viscous_n_s_per_m.value, tr.viscous_n_s_per_m),
                        f.points,
                        f.reduced_chi2
                    );
                }
                println!("  sigma0 {:+.1}%  rejected {:?}", (id.sigma0_n_per_m.value / t.sigma0_n_per_m - 1.0) * 100.0, id.rejected);
                for b in &id.tests {
                    println!("    test {:+} {:5.1} N/s breakaway {:?} tracking {:.2}", b.sign, b.rate_n_s, b.breakaway_n, b.tracking_error_n);
                }
            }
            Err(e) => println!("seed {seed}: error {e}"),
        }
    }
}
