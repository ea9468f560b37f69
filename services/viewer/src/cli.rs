//! The `pneuservo-viewer` command line: `live` bridges a running process set (what
//! `pneuservo up --viewer ...` starts), `inspect` summarizes an .rrd. An offline run is shown by
//! `pneuservo sim --viewer ...`, through the same [`Recorder`].

use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand};

use crate::mode::ViewerMode;
use crate::recorder::{new_recording_id, Recorder, RecorderOptions, RecorderStats};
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
    /// Summarize an .rrd: series, sample counts, ranges, blueprint.
    Inspect {
        file: PathBuf,
        /// Also print the samples of this series with seq in FROM..TO, e.g. friction/true:470:700.
        #[arg(long)]
        dump: Option<String>,
    },
}

/// The whole program: open the destination, bridge the set, report.
/// Returns the recorder's counters, `None` for `inspect`.
pub fn run(cli: Cli) -> Result<Option<RecorderStats>, ViewerError> {
    let args = match &cli.command {
        Command::Inspect { file, dump } => {
            crate::inspect::inspect(file, dump.as_deref())?;
            return Ok(None);
        }
        Command::Live(args) => args,
    };
    let mut options = RecorderOptions::new(cli.recording_id.clone().unwrap_or_else(new_recording_id));
    options.decimation = cli.decimate;
    options.batch_cycles = cli.batch;
    options.max_delay = Duration::from_millis(cli.max_delay_ms);
    // The config is loaded once, before the recorder opens: its blueprint carries the window.
    let loaded = args.load().map_err(|e| ViewerError::Settings(e.to_string()))?;
    options.set_window(cli.window, loaded.params.viewer_window_s);
    if let Some(path) = &cli.fallback {
        options.spawn_fallback = path.clone();
    }
    options.recording_name = Some(format!("live {}", args.domain));
    options.paced = true;
    let stop = pneuservo_runtime::signals::stop_on_signals().map_err(|e| ViewerError::Ipc(e.to_string()))?;
    crate::live::lower_priority();
    let mut recorder = Recorder::open(&cli.viewer, &options)?;
    eprintln!("pneuservo-viewer: {} (recording id {})", recorder.destination(), options.recording_id);
    let started = Instant::now();
    let live = crate::live::run_live(args, &loaded, &mut recorder, &stop)?;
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
    recorder.finish(pneuservo_runtime::cli::VIEWER_FINISH_TIMEOUT).map(Some)
}
