//! Fuzz target: dao-host's command line, in process, over mutated JSON scenarios and flags.
//!
//! An input is `[command byte] [flags text] 0x00 [scenario JSON]`. The scenario is written to
//! `s.json` in this process's own directory under `/dev/shm` (the working directory, so every
//! output a flag names lands there too; a token holding `/` is dropped), the command is one of
//! [`COMMANDS`] picked by the first byte, and the flags are the whitespace-separated tokens of
//! the text. A command line clap refuses is skipped; every other one runs to `Ok` or `Err`. A
//! panic, an abort (a failed allocation included) or a run past libFuzzer's `-timeout` is a
//! crash. The host's limits are lowered for the run (`DAO_MEMORY_LIMIT=256M`,
//! `DAO_WORK_LIMIT=10^7`), so a scenario asking for more is refused quickly, as it must be.

#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use clap::Parser;
use libfuzzer_sys::fuzz_target;

/// The commands fuzzed: every one that reads a scenario and finishes in milliseconds on the
/// seeds (`mission` and `paper` take seconds per run).
const COMMANDS: [&str; 5] = ["eval", "encode", "decode", "plan", "gradcheck"];

/// This process's working directory, made once, with the lowered limits set.
fn workdir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = PathBuf::from(format!("/dev/shm/dao-fuzz-cli-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("a work directory under /dev/shm");
        std::env::set_current_dir(&dir).expect("the work directory");
        // SAFETY: set once, before any thread of the target reads the environment.
        unsafe {
            std::env::set_var("DAO_MEMORY_LIMIT", "256M");
            std::env::set_var("DAO_WORK_LIMIT", "10000000");
        }
        dir
    })
}

fuzz_target!(|data: &[u8]| {
    workdir();
    let Some(split) = data.iter().position(|b| *b == 0) else { return };
    let (head, json) = (&data[..split], &data[split + 1..]);
    let Some((&pick, flags)) = head.split_first() else { return };
    if std::fs::write("s.json", json).is_err() {
        return;
    }
    let command = COMMANDS[usize::from(pick) % COMMANDS.len()];
    let flags = String::from_utf8_lossy(flags);
    let mut argv = vec!["dao-host".to_string(), command.to_string(), "s.json".to_string()];
    argv.extend(flags.split_whitespace().filter(|t| !t.contains('/')).map(str::to_string));
    let Ok(cli) = dao_host::cli::Cli::try_parse_from(&argv) else { return };
    let _ = dao_host::cli::run(&cli);
});
