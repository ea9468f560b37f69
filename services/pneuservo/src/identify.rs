//! `pneuservo identify friction RUN.pnlog...`: the friction fit of logged experiment runs → a
//! `[friction]` section that `--config` accepts, a table, optionally JSON and a plot. Nothing is
//! written unless the whole identification succeeded.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use pneuservo_core::config::params::Params;
use pneuservo_core::config::Config;
use pneuservo_study::identification::{identify_runs, section_toml, table, to_json};

use crate::cli::IdentifyFrictionArgs;

/// The command: fit, then write the section, the plot, the table or JSON.
pub fn run(args: &IdentifyFrictionArgs, out: &mut dyn Write) -> Result<()> {
    let started = std::time::Instant::now();
    // One log twice would count its segments twice (and shrink the standard errors by √2); an
    // output over a log would destroy it.
    pneuservo_runtime::same_file::refuse_duplicates(&args.runs)?;
    let runs: Vec<&std::path::Path> = args.runs.iter().map(|p| p.as_path()).collect();
    for (output, what) in [(&args.out, "--out file"), (&args.plot, "--plot file")] {
        if let Some(output) = output {
            pneuservo_runtime::same_file::refuse_output_over_input(output, &runs, what)?;
        }
    }
    let id = identify_runs(&args.runs)?;
    let text = section_toml(&id);
    // The section must be one `--config` accepts: checked before anything is written.
    let config = Config::from_toml_str(&text).context("the identified section does not parse (a bug)")?;
    Params::new(&config).context("the identified parameters are not a valid config")?;
    if let Some(plot) = &args.plot {
        pneuservo_study::identify_plot::draw(&id, plot)?;
    }
    if let Some(file) = &args.out {
        write_file(file, &text)?;
    }
    if args.json {
        writeln!(out, "{}", to_json(&id))?;
    } else {
        write!(out, "{}", table(&id))?;
        match &args.out {
            Some(file) => writeln!(out, "wrote {}", file.display())?,
            None => write!(out, "\n{text}")?,
        }
        if let Some(plot) = &args.plot {
            writeln!(out, "wrote {}", plot.display())?;
        }
        writeln!(out, "fit wall time {:.2} s", started.elapsed().as_secs_f64())?;
    }
    Ok(())
}

fn write_file(path: &Path, text: &str) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}
