use clap::Parser;

fn main() -> std::process::ExitCode {
    tracing_subscriber::fmt().with_env_filter(tracing_subscriber::EnvFilter::from_default_env()).with_writer(std::io::stderr).init();
    let cli = pneuservo::cli::Cli::parse();
    match pneuservo::run(cli, &mut std::io::stdout().lock()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pneuservo: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
