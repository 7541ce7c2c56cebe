//! The `synergy` binary: see `synergy --help`.

fn main() -> std::process::ExitCode {
    synergy::cli::main()
}
