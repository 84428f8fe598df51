//! dao-host: the command-line harness around dao-core (filled by later issues).

fn main() {
    println!("dao-host {}: the command line arrives with the scenario issue", env!("CARGO_PKG_VERSION"));
}
