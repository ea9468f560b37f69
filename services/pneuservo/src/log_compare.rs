//! `pneuservo log compare RUN... [--plot FILE.png] [--json]`: the metrics of logged runs side by
//! side (`pneuservo_launcher::compare`), and their overlay plot (`compare_plot`).

use std::io::Write;

use anyhow::{bail, Context, Result};

use crate::cli::CompareArgs;

pub fn run(args: &CompareArgs, out: &mut dyn Write) -> Result<()> {
    if let Some(plot) = &args.plot {
        if !plot.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
            bail!("--plot {}: the plot is a PNG file; give a name ending in .png", plot.display());
        }
        let runs: Vec<&std::path::Path> = args.runs.iter().map(|r| r.as_path()).collect();
        pneuservo_runtime::same_file::refuse_output_over_input(plot, &runs, "plot file")?;
    }
    let runs = pneuservo_launcher::compare_runs(&args.runs)?;
    if let Some(plot) = &args.plot {
        pneuservo_study::compare_plot::draw(&runs, plot).with_context(|| format!("cannot draw {}", plot.display()))?;
    }
    if args.json {
        writeln!(out, "{}", pneuservo_launcher::compare_json(&runs)).context("cannot write to stdout")?;
    } else {
        write!(out, "{}", pneuservo_launcher::compare_text(&runs)).context("cannot write to stdout")?;
        if let Some(plot) = &args.plot {
            writeln!(out, "wrote {}", plot.display()).context("cannot write to stdout")?;
        }
    }
    Ok(())
}
