use ar_cli::commands::{self, Cli};
use clap::Parser;

fn main() {
    let cli = Cli::parse();
    match commands::dispatch(cli) {
        Ok(()) => {}
        Err(e) => {
            // One line; config errors exit 2, everything else 1.
            let code = if e.downcast_ref::<ar_cli::config::ConfigError>().is_some() {
                2
            } else {
                1
            };
            let msg = format!("{e:#}").replace('\n', " ");
            eprintln!("arsim: error: {msg}");
            std::process::exit(code);
        }
    }
}
