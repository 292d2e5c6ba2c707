//! `dsloc`: the binary is a thin shell over the library.

fn main() -> std::process::ExitCode {
    dsloc::cli::main()
}
