use clap::Parser as _;

fn main() -> anyhow::Result<()> {
    let cli = pneuservo_viewer::Cli::parse();
    let Some(stats) = pneuservo_viewer::run(cli)? else { return Ok(()) };
    eprintln!(
        "pneuservo-viewer: {} cycles kept of {} pushed, {} samples in {} batches, {} cycles dropped while no viewer was connected, {} dropped while behind, {} reconnects",
        stats.kept, stats.pushed, stats.samples, stats.flushes, stats.dropped, stats.behind, stats.reconnects
    );
    Ok(())
}
