//! `make validate`: kdfem's figures against the dissertation's (filled in with the ESN solver).
fn main() -> std::process::ExitCode {
    eprintln!("validate: no figure to compare yet (the ESN solver is not available)");
    std::process::ExitCode::from(1)
}
