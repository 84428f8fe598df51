//! `--threads` changes the speed of `eval` and `plan`, never their output: the bands of cells
//! are fixed by the core and their partial sums are added in band order.
//!
//! (In the dao-host package because only its own tests can locate the binary.)

use crate::common::ok_bytes as run;

#[test]
fn one_two_and_three_threads_give_identical_results() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 41 x 41 cells: four bands of 512 cells, so three threads get unequal shares.
    run(&["preset", "paper", "--grid", "41", "--steps", "40", "--p0", "sum", "-o", "s.dao"], d);
    let mut evals = Vec::new();
    let mut plans = Vec::new();
    for threads in ["1", "2", "3"] {
        evals.push(run(&["eval", "s.dao", "--json", "--threads", threads], d));
        let plan = format!("plan{threads}.json");
        run(&["plan", "s.dao", "--max-iters", "8", "--threads", threads, "-o", &plan], d);
        plans.push(std::fs::read(d.join(plan)).unwrap());
    }
    assert!(evals.windows(2).all(|w| w[0] == w[1]));
    assert!(plans.windows(2).all(|w| w[0] == w[1]));
    assert!(!plans[0].is_empty());
}
