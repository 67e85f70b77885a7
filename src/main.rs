//! The `rehabsim` command: a thin layer over the library.

fn main() -> std::process::ExitCode {
    rehabsim::cli::main()
}
