use ar_cli::cli::Cli;
use ar_cli::commands::{self, Interrupted};
use clap::Parser;

fn main() {
    // A closed pipe (`arsim run ... | head -1`) ends the process quietly, as it does any
    // Unix filter, instead of a panic in `println!`. Results are published before anything
    // is printed, so they are whole either way.
    // SAFETY: called first in `main`, before any thread exists; restoring the default
    // action of SIGPIPE has no other effect on the process.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => exit_on_usage(&e),
    };
    if let Err(e) = commands::dispatch(cli) {
        if let Some(i) = e.downcast_ref::<Interrupted>() {
            eprintln!("arsim: {i}");
            std::process::exit(i.code);
        }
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

/// `--help` and `--version` print as clap writes them; a usage error is one line (what clap
/// says is wrong, and the usage of the command), exit code 2.
fn exit_on_usage(e: &clap::Error) -> ! {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit();
    }
    // clap writes the error, a blank line, tips, the usage line and a pointer to --help;
    // keep the error paragraph and the usage line, on one line.
    let text = e.render().to_string();
    let mut paragraph = Vec::new();
    for l in text.lines().map(str::trim) {
        if l.is_empty() {
            if !paragraph.is_empty() {
                break;
            }
            continue;
        }
        paragraph.push(l);
    }
    let what = paragraph.join(" ");
    let what = what.strip_prefix("error: ").unwrap_or(&what);
    let usage = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("Usage: "))
        .unwrap_or("arsim --help");
    eprintln!("arsim: error: {what} (usage: {usage})");
    std::process::exit(2);
}
