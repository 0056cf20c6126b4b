//! The `segflow` command line; all work is done in the `cases` library.

fn main() -> std::process::ExitCode {
    cases::cli::main()
}
