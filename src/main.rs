//! The `pirouette` command: parses arguments and runs one command (the commands live in `cli/`).

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
