//! `pneuservo up --restart on-failure`: a stage killed mid-run (SIGKILL, real time) is started
//! again; the watchdog holds the valves safe in the gap, no command is ever non-finite, and the
//! set tracks again.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use pneuservo_core::config::Config;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::samples::{command_mode, watchdog};
use pneuservo_interfaces::Role;
use pneuservo_launcher::{RestartPolicy, UpOptions};
use pneuservo_logger::{Log, Record};
use pneuservo_process_tests::{bin_dir, domain, pid_of, temp_dir, with_watchdog};

const WATCHDOG: Duration = Duration::from_secs(240);
const MAX_MISSED: u64 = 10;

fn killed_and_restarted(role: Role, kind: &'static str, test: &'static str) {
    with_watchdog(WATCHDOG, move || {
        let toml = format!("[controller]\nkind = \"{kind}\"\n[safety]\nmax_missed_cycles = {MAX_MISSED}\n");
        let config = Config::from_toml_str(&toml).expect("config");
        let params = pneuservo_core::params::Params::new(&config).expect("params");
        let trajectory = Trajectory::parse("sine:0.15,0.05,0.2").expect("trajectory");
        let dir = temp_dir(test);
        let mut opts = UpOptions::new(config, toml, trajectory.clone());
        opts.duration_s = Some(8.0);
        opts.log_dir = dir.clone();
        opts.domain = domain(test);
        opts.bin_dir = Some(bin_dir());
        opts.restart = RestartPolicy::OnFailure;
        let set_domain = opts.domain.clone();
        let running = std::thread::spawn(move || pneuservo_launcher::up(&opts));
        // Kill the stage once the set has run for a while.
        let started = Instant::now();
        let pid = loop {
            if let Some(pid) = pid_of(role.binary(), &set_domain) {
                break pid;
            }
            assert!(started.elapsed() < Duration::from_secs(60), "{} never started", role.binary());
            std::thread::sleep(Duration::from_millis(20));
        };
        std::thread::sleep(Duration::from_secs(3));
        // SAFETY: kill(2) on a child of the set under test.
        unsafe {
            libc::kill(pid as libc::pid_t, libc::SIGKILL);
        }
        let report = running.join().expect("up thread").expect("the run survives the kill");
        assert_eq!(report.restarts.len(), 1, "{:?}", report.restarts);
        assert_eq!(report.restarts[0].service, role.name());
        assert!(report.restarts[0].how.contains("SIGKILL"), "{:?}", report.restarts);
        assert_eq!(report.log.lost, 0, "the logger lost samples");

        let log = Log::read(&report.log_path).expect("log");
        let mut truth = HashMap::new();
        let mut statuses = Vec::new();
        let mut commands = Vec::new();
        let mut traces = Vec::new();
        let mut modes = Vec::new();
        for r in &log.records {
            match r {
                Record::Truth(t) => {
                    truth.insert(t.header.seq, t.x_m);
                }
                Record::Status(s) => statuses.push((s.header.seq, s.watchdog)),
                Record::Command(c) => {
                    commands.push((c.header.seq, c.u1_v, c.u2_v));
                    modes.push((c.header.seq, c.mode));
                }
                Record::Trace(t) => traces.push((t.header.seq, t.x1d_m)),
                _ => {}
            }
        }
        assert!(commands.iter().all(|&(_, u1, u2)| u1.is_finite() && u2.is_finite()), "a non-finite command");
        // The gap: the longest run of cycles without a command.
        let seqs: Vec<u64> = commands.iter().map(|c| c.0).collect();
        let (gap_from, gap_to) = seqs.windows(2).map(|w| (w[0], w[1])).max_by_key(|(a, b)| b.saturating_sub(*a)).expect("commands");
        let restarted_at = if role == Role::Observer {
            // The controller goes on without the friction estimate (plain MSS, flagged): no gap.
            assert!(gap_to - gap_from <= MAX_MISSED, "commands stopped for {} cycles without the observer", gap_to - gap_from);
            let fallback: Vec<u64> = modes.iter().filter(|(_, m)| *m == command_mode::LUGRE_FALLBACK_MSS).map(|(k, _)| *k).collect();
            assert!(fallback.len() > 10, "no fallback cycles: was the observer killed?");
            fallback[fallback.len() - 1]
        } else {
            assert!(gap_to - gap_from > MAX_MISSED, "no gap in the commands: was {} killed?", role.name());
            let first_safe = statuses
                .iter()
                .filter(|(k, w)| *k > gap_from && *w == watchdog::SAFE_STATE)
                .map(|(k, _)| *k)
                .min()
                .expect("the valves went safe in the gap");
            assert!(first_safe - gap_from <= MAX_MISSED + 1, "safe state at cycle {first_safe}, last command at {gap_from}");
            gap_to
        };
        // Tracking again within 2 s of the first new command, and from then on.
        let period_s = params.period.s;
        let back = restarted_at + (2.0 / period_s) as u64;
        let errors_mm: Vec<f64> = traces.iter().filter(|(k, _)| *k >= back).filter_map(|(k, x1d)| truth.get(k).map(|x| (x - x1d).abs() * 1e3)).collect();
        assert!(errors_mm.len() > 1000, "too few cycles after the restart: {}", errors_mm.len());
        let worst = errors_mm.iter().copied().fold(0.0, f64::max);
        eprintln!(
            "{test}: longest gap between commands {gap_from}..{gap_to}, back at cycle {restarted_at}, worst error from 2 s after {worst:.3} mm"
        );
        // Under 1 mm, or no worse than the same run without the fault (plain MSS on this sine
        // peaks at about 2 mm at each reversal, restart or not).
        let offline = pneuservo_core::closed_loop::simulate(&params, &trajectory, Some(8.0)).expect("offline");
        let undisturbed = offline.records.iter().filter(|r| r.seq >= back).map(|r| (r.truth.state.x_m - r.reference.x_m).abs() * 1e3).fold(0.0, f64::max);
        eprintln!("{test}: the run without the fault peaks at {undisturbed:.3} mm there");
        // A loop starved by the machine (missed cycles besides the gap) tracks worse with or
        // without a restart.
        let missed = report.missed_cycles.saturating_sub(gap_to - gap_from) as f64 / report.cycles.max(1) as f64;
        if missed < 0.01 {
            assert!(worst < 1.0f64.max(1.2 * undisturbed), "tracking error {worst} mm 2 s after the restart (without the fault {undisturbed} mm)");
        } else {
            eprintln!("{test}: {:.1} % of the cycles missed: the tracking is not judged", missed * 100.0);
        }
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn a_killed_controller_is_restarted_and_the_set_tracks_again_mss() {
    killed_and_restarted(Role::Controller, "mss", "restart-ctl-mss");
}

#[test]
fn a_killed_controller_is_restarted_and_the_set_tracks_again_lugre() {
    killed_and_restarted(Role::Controller, "lugre", "restart-ctl-lugre");
}

#[test]
fn a_killed_estimator_is_restarted_and_the_set_tracks_again() {
    killed_and_restarted(Role::Estimator, "lugre", "restart-est");
}

#[test]
fn a_killed_observer_is_restarted_and_the_set_tracks_again() {
    killed_and_restarted(Role::Observer, "lugre", "restart-obs");
}
