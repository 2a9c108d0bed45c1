//! The command-line tests, one binary: each module below was a test file of its own, each of
//! which compiled and linked the engine's generic step again (several call the library beside
//! the binary); as one crate it is optimised once (the suite's build time, README).

mod accuracy;
mod bad_input;
mod collide;
mod fit;
mod shear;
mod transient;

/// The binary under test.
pub fn granular() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_granular"))
}

/// `contents` written to `name` in this process's scratch folder for `module` (one folder a
/// module, so that their files never meet): its path.
pub fn scratch_in(module: &str, name: &str, contents: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("granular-cli-{module}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}
