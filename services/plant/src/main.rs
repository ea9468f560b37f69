use clap::Parser;
use pneuservo_runtime::cli::{service_main, CommonArgs};

/// pneuservo plant simulator: the clock master in place of the DAQ bridge.
#[derive(Debug, Parser)]
#[command(name = "pneuservo-plant", version)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Wait for each cycle's command instead of pacing at Ts (deterministic, as fast as possible).
    #[arg(long)]
    lockstep: bool,
    /// Stop the loop when the run's cycle count reaches N, then idle until SIGTERM (default: run
    /// forever).
    #[arg(long, value_name = "N")]
    cycles: Option<u64>,
    /// The first cycle to run: a clock master started again mid-run (`pneuservo up --restart
    /// on-failure`) picks up the run's cycle count here (default 0: a run's start).
    #[arg(long, value_name = "SEQ", default_value_t = 0)]
    first_seq: u64,
    /// When `--first-seq` was due (CLOCK_MONOTONIC, ns): the cycles that went by since are
    /// skipped, so the count stays on the run's wall clock.
    #[arg(long, value_name = "NS", requires = "first_seq")]
    first_seq_due_ns: Option<u64>,
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    service_main("plant", |stop| {
        let loaded = args.common.load()?;
        let opts = pneuservo_plant::ClockOptions { lockstep: args.lockstep, cycles: args.cycles, first_seq: args.first_seq, first_seq_due_ns: args.first_seq_due_ns, config: Some(loaded.config.clone()) };
        pneuservo_plant::run(&loaded.params, &opts, &args.common.domain, args.common.iceoryx2_config.as_deref(), &stop).map(|_| ())
    })
}
