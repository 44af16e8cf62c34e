//! `netcast-study`: sweeps, merges and optimisations from the command line (the
//! same commands as `netcast sweep` / `netcast optimize`).

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() || args[0] == "--help" || args[0] == "-h" {
        println!("{}", netcast_study::cli::USAGE);
        return;
    }
    netcast_io::interrupt::install();
    let code = match netcast_study::cli::parse(&args).and_then(|c| netcast_study::cli::execute(&c)) {
        Ok(code) => code,
        Err(netcast_study::Error::Interrupted { signal, message }) => {
            eprintln!("interrupted by {}: {message}", netcast_core::stop::signal_name(signal));
            netcast_io::interrupt::exit_code(signal)
        }
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    };
    std::process::exit(code);
}
