//! The `pneuservo-viewer` command line. `sim` plays an offline run of the very loop the process
//! set runs (`pneuservo_core::closed_loop::simulate`) through the [`Recorder`]: a viewer demo and
//! the source of the README screenshot. The live bridge (iceoryx2 subscriptions) feeds the same
//! [`Recorder`] with the same [`ViewerCycle`]s.

use std::path::PathBuf;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use clap::{Parser, Subcommand};
use pneuservo_core::config::{Config, ControllerKind};
use pneuservo_core::params::Params;
use pneuservo_core::trajectory::Trajectory;

use crate::cycle::ViewerCycle;
use crate::mode::ViewerMode;
use crate::recorder::{Recorder, RecorderOptions, RecorderStats};
use crate::ViewerError;

/// pneuservo viewer bridge: the loop's traces in a Rerun viewer.
#[derive(Debug, Parser)]
#[command(name = "pneuservo-viewer", version)]
pub struct Cli {
    /// Where the traces go: spawn | connect[=URL] | save=FILE | off.
    #[arg(long, default_value = "spawn", global = true)]
    pub viewer: ViewerMode,
    /// Recording id (one per run; a restarted bridge passes the same id). Default: a new id.
    #[arg(long, global = true)]
    pub recording_id: Option<String>,
    /// Keep every Nth cycle.
    #[arg(long, default_value_t = 1, global = true)]
    pub decimate: u32,
    /// Send a batch every N kept cycles …
    #[arg(long, default_value_t = 1000, global = true)]
    pub batch: usize,
    /// … or when the oldest buffered cycle is this old, ms.
    #[arg(long, default_value_t = 100, global = true)]
    pub max_delay_ms: u64,
    /// Show only the last SECONDS of cycle time in every view (live: scrolling with the newest
    /// data; a file: its end). Default: the config's `viewer.window_s` (5 s) live, the whole run
    /// in a file; 0: the whole run.
    #[arg(long, global = true)]
    pub window: Option<f64>,
    /// `spawn` without a `rerun` binary saves here (default: pneuservo-<recording id>.rrd).
    #[arg(long, global = true)]
    pub fallback: Option<PathBuf>,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Bridge a running set (`pneuservo up --viewer ...` starts this) until SIGTERM/SIGINT.
    Live(pneuservo_runtime::cli::CommonArgs),
    /// Simulate offline (the same code as `pneuservo sim`) and show the run.
    Sim(SimArgs),
    /// Summarize an .rrd: series, sample counts, ranges, blueprint.
    Inspect {
        file: PathBuf,
        /// Also print the samples of this series with seq in FROM..TO, e.g. friction/true:470:700.
        #[arg(long)]
        dump: Option<String>,
    },
}

#[derive(Debug, clap::Args)]
pub struct SimArgs {
    /// step:X | sine:X0,A,F | ... (see `pneuservo sim`).
    #[arg(long, default_value = "sine:0.15,0.1,0.5")]
    pub trajectory: String,
    /// mss | lugre (default: the config's).
    #[arg(long)]
    pub controller: Option<String>,
    /// Run length, s (default: the trajectory's).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Config file (TOML); default: the built-in defaults.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Send the cycles at the loop's pace (as a live run would) instead of all at once.
    #[arg(long)]
    pub realtime: bool,
}

/// A recording id unique to this start: `pneuservo-<unix ms>-<pid>`.
pub fn new_recording_id() -> String {
    let ms = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_millis()).unwrap_or(0);
    format!("pneuservo-{ms}-{}", std::process::id())
}

/// Builds the parameters of `args` (config file, controller override).
pub fn sim_params(args: &SimArgs) -> Result<Params, ViewerError> {
    let mut config = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|source| ViewerError::Io { path: path.clone(), source })?;
            Config::from_toml_str(&text).map_err(|e| ViewerError::Config { path: path.clone(), message: e.to_string() })?
        }
        None => Config::default(),
    };
    if let Some(kind) = &args.controller {
        config.controller.kind = match kind.as_str() {
            "mss" => ControllerKind::Mss,
            "lugre" => ControllerKind::Lugre,
            other => {
                return Err(ViewerError::Config {
                    path: PathBuf::from("--controller"),
                    message: format!("unknown controller {other:?}: expected mss or lugre"),
                })
            }
        };
    }
    Ok(Params::new(&config)?)
}

/// Simulates offline and records every cycle.
pub fn record_sim(args: &SimArgs, params: &Params, recorder: &mut Recorder) -> Result<u64, ViewerError> {
    let trajectory = Trajectory::parse(&args.trajectory)?;
    let run = pneuservo_core::closed_loop::simulate(&params, &trajectory, args.duration)?;
    let period_ns = params.period.ns;
    recorder.event(0, 0, &crate::recorder::reference_event(&trajectory.to_string(), 0, 1))?;
    let start = Instant::now();
    for record in &run.records {
        let cycle = ViewerCycle::from_record(record, period_ns);
        recorder.push(&cycle)?;
        if args.realtime {
            let due = start + Duration::from_nanos(cycle.t_ns);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
    }
    Ok(run.records.len() as u64)
}

/// Prints what [`crate::rrd::read_rrd`] finds in `file`. A closed stdout (`| head`) ends the
/// listing quietly.
pub fn inspect(file: &std::path::Path, dump: Option<&str>) -> Result<(), ViewerError> {
    let contents = crate::rrd::read_rrd(file)?;
    match write_inspection(&mut std::io::stdout().lock(), &contents, dump) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(ViewerError::Io { path: PathBuf::from("<stdout>"), source: e }),
        _ => Ok(()),
    }
}

fn write_inspection(out: &mut impl std::io::Write, contents: &crate::rrd::RrdContents, dump: Option<&str>) -> std::io::Result<()> {
    writeln!(out, "recordings: {:?}, applications: {:?}", contents.recording_ids, contents.application_ids)?;
    writeln!(out, "blueprint stores: {}, activations (active, default): {:?}", contents.blueprint_stores.len(), contents.blueprint_activations)?;
    for (class, views) in &contents.views {
        writeln!(out, "{class} views: {}", views.join(" | "))?;
    }
    writeln!(out, "containers: {}", contents.containers.join(" | "))?;
    for (seq, text) in &contents.events {
        writeln!(out, "event at seq {seq}: {text}")?;
    }
    writeln!(out, "{:<22} {:>8} {:>10} {:>10} {:>12} {:>12}  name", "series", "samples", "first seq", "last seq", "min", "max")?;
    for (path, data) in &contents.series {
        let min = data.values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = data.values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        writeln!(
            out,
            "{path:<22} {:>8} {:>10} {:>10} {min:>12.4} {max:>12.4}  {}",
            data.len(),
            data.seq.first().copied().unwrap_or(-1),
            data.seq.last().copied().unwrap_or(-1),
            contents.series_names.get(path).map(String::as_str).unwrap_or("-")
        )?;
    }
    if let Some(spec) = dump {
        let mut parts = spec.split(':');
        let path = parts.next().unwrap_or_default();
        let from: i64 = parts.next().and_then(|v| v.parse().ok()).unwrap_or(0);
        let to: i64 = parts.next().and_then(|v| v.parse().ok()).unwrap_or(i64::MAX);
        if let Some(data) = contents.series.get(path) {
            for ((seq, t), v) in data.seq.iter().zip(&data.t_ns).zip(&data.values) {
                if (from..to).contains(seq) {
                    writeln!(out, "{path} seq {seq} t {:.6} s: {v}", *t as f64 * 1e-9)?;
                }
            }
        }
    }
    Ok(())
}

/// The whole program: open the destination, play the command, report.
/// Returns the recorder's counters, `None` for `inspect`.
pub fn run(cli: Cli) -> Result<Option<RecorderStats>, ViewerError> {
    if let Command::Inspect { file, dump } = &cli.command {
        inspect(file, dump.as_deref())?;
        return Ok(None);
    }
    let mut options = RecorderOptions::new(cli.recording_id.clone().unwrap_or_else(new_recording_id));
    options.decimation = cli.decimate;
    options.batch_cycles = cli.batch;
    options.max_delay = Duration::from_millis(cli.max_delay_ms);
    // The config is loaded once, before the recorder opens: its blueprint carries the window.
    let live_config = match &cli.command {
        Command::Live(args) => Some(pneuservo_runtime::cli::load_config(args.config.as_deref()).map_err(|e| ViewerError::Ipc(format!("{e:#}")))?),
        _ => None,
    };
    let sim_params = match &cli.command {
        Command::Sim(args) => Some(sim_params(args)?),
        _ => None,
    };
    let config_window_s = live_config.as_ref().map(|l| &l.params).or(sim_params.as_ref()).map(|p| p.viewer_window_s);
    let seconds = |w: f64| (w > 0.0).then(|| Duration::from_secs_f64(w));
    if let Some(window) = cli.window {
        options.live_window = seconds(window);
        options.file_window = seconds(window);
    } else if let Some(window) = config_window_s {
        options.live_window = seconds(window);
    }
    if let Some(path) = &cli.fallback {
        options.spawn_fallback = path.clone();
    }
    options.recording_name = match &cli.command {
        Command::Sim(args) => Some(format!("sim {}", args.trajectory)),
        Command::Live(args) => Some(format!("live {}", args.domain)),
        Command::Inspect { .. } => None,
    };
    if let Command::Live(_) = &cli.command {
        options.paced = true;
        pneuservo_runtime::signals::install_signal_handlers().map_err(|e| ViewerError::Ipc(e.to_string()))?;
        crate::live::lower_priority();
    }
    let mut recorder = Recorder::open(&cli.viewer, &options)?;
    eprintln!("pneuservo-viewer: {} (recording id {})", recorder.destination(), options.recording_id);
    match (&cli.command, &live_config, &sim_params) {
        (Command::Sim(args), _, Some(params)) => {
            let cycles = record_sim(args, params, &mut recorder)?;
            eprintln!("pneuservo-viewer: {cycles} cycles");
        }
        (Command::Live(args), Some(loaded), _) => {
            let started = Instant::now();
            let live = crate::live::run_live(args, loaded, &mut recorder)?;
            let cpu = crate::cpu::process_cpu_time().as_secs_f64();
            eprintln!(
                "pneuservo-viewer: {} cycles shown, {} measurements dropped while behind, {} samples too late, at most {} cycles behind the loop; CPU {cpu:.2} s in {:.1} s ({:.1} % of a core)",
                live.cycles,
                live.behind_drops,
                live.late_samples,
                live.max_backlog_cycles,
                started.elapsed().as_secs_f64(),
                100.0 * cpu / started.elapsed().as_secs_f64().max(1e-9)
            );
            let u = crate::cpu::usage();
            eprintln!(
                "pneuservo-viewer: user {:.2} s, system {:.2} s, {} minor page faults, {} voluntary and {} involuntary context switches",
                u.user.as_secs_f64(),
                u.system.as_secs_f64(),
                u.minor_faults,
                u.voluntary_switches,
                u.involuntary_switches
            );
        }
        (Command::Sim(_), _, None) | (Command::Live(_), None, _) | (Command::Inspect { .. }, _, _) => {}
    }
    recorder.finish(Duration::from_secs(10)).map(Some)
}
