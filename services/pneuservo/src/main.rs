use clap::Parser;

fn main() -> std::process::ExitCode {
    pneuservo::init_tracing();
    let cli = pneuservo::cli::Cli::parse();
    let result = pneuservo::run(cli, &mut std::io::stdout().lock());
    pneuservo::exit_code(result)
}
