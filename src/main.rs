//! The `envelope` binary: parse, run, map the result to an exit code.
//!
//! Exit codes: 0 success; 1 the run finished but failed an assertion the
//! user asked for; 2 usage or input error (bad flag, bad config).

mod cli;

fn main() {
    let code = match cli::run() {
        Ok(code) => code,
        // A closed stdout (`envelope check ... | head`) is not an error.
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            0
        }
        Err(e) => {
            eprintln!("envelope: error: {e:#}");
            2
        }
    };
    std::process::exit(code);
}
