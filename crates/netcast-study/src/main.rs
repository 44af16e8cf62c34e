//! `netcast-study`: sweeps, merges and optimisations from the command line, with
//! the arguments of `netcast sweep` / `netcast sweep merge` / `netcast optimize`
//! ([`netcast_study::cli`]). Exit codes as `netcast`'s: 0 done, 1 an error of the
//! study (a plan, a folder), 2 bad arguments (a malformed `--shard` among them), 3
//! stopped by `--limit`.

use netcast_study::cli::{self, Parsed};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() {
        println!("{}", cli::USAGE);
        return;
    }
    let parsed = match cli::parse_args(&args) {
        Ok(Parsed::Help) => {
            println!("{}", cli::USAGE);
            return;
        }
        Ok(Parsed::Version) => {
            println!("netcast-study {}", netcast_core::VERSION);
            return;
        }
        Ok(Parsed::Run(c)) => Ok(c),
        Err(e) => Err(e),
    };
    netcast_io::interrupt::install();
    let code = match parsed.and_then(|c| cli::execute(&c)) {
        Ok(code) => code,
        Err(netcast_study::Error::Interrupted { signal, message }) => {
            eprintln!("interrupted by {}: {message}", netcast_core::stop::signal_name(signal));
            netcast_io::interrupt::exit_code(signal)
        }
        Err(e @ (netcast_study::Error::Usage(_) | netcast_study::Error::Shard(_))) => {
            eprintln!("error: {e}");
            2
        }
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    };
    std::process::exit(code);
}
