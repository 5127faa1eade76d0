//! The `pirouette` command: parses arguments and runs one command. It stays this thin: to add or
//! change a command, touch `cli/` (each command is a file there).

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
