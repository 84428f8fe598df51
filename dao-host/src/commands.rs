//! What each `dao-host` command does: it reads its inputs, validates them through the device's
//! decoder, computes, and only then writes its output (atomically), so bad input never creates
//! an output file.

use std::fmt::Write as _;
use std::path::Path;

use dao_core::Real;

use crate::capacity::HostControls;
use crate::cli::{
    Cli, Command, DecodeArgs, EncodeArgs, EvalArgs, Fixtures, FleetArgs, GradcheckArgs, PaperArgs, Preset,
};
use crate::controls_file;
use crate::error::{Error, InFile, Result};
use crate::evaluator::{Evaluation, Evaluator, Precision};
use crate::fixtures;
use crate::gradcheck::{self, Rule};
use crate::io::{self, Destination, Format};
use crate::json_text;
use crate::plan;
use crate::preset::{self, FleetOptions, PaperOptions};
use crate::scenario;

/// Runs the command of `cli`. `Ok` means exit code 0; see [`Error::exit_code`] otherwise.
pub fn run(cli: &Cli) -> Result<()> {
    match &cli.command {
        Command::Preset(Preset::Paper(args)) => preset_paper(args),
        Command::Preset(Preset::Fleet(args)) => preset_fleet(args),
        Command::Encode(args) => encode(args),
        Command::Decode(args) => decode(args),
        Command::Eval(args) => eval(args),
        Command::Gradcheck(args) => gradcheck(args),
        Command::Plan(args) => plan::command(args),
        Command::Fixtures(Fixtures::Init(args)) => {
            let names = fixtures::init(&args.dir)?;
            println!(
                "wrote {} fixture scenarios to {}; now run: dao-host fixtures bless {}",
                names.len(),
                args.dir.display(),
                args.dir.display()
            );
            Ok(())
        }
        Command::Fixtures(Fixtures::Bless(args)) => {
            let names = fixtures::bless(&args.dir)?;
            println!("blessed {} fixtures in {} from the float64 dense reference", names.len(), args.dir.display());
            Ok(())
        }
        Command::Paper(a) => {
            let mut o = crate::paper::Options::new(&a.out, a.quick);
            o.planning.threads = a.threads.map_or(0, |t| t as usize);
            o.planning.max_iterations = a.max_iters as usize;
            crate::paper::command(&o)
        }
        Command::Bench(a) => crate::bench::command(&crate::bench::BenchOptions {
            runs: a.runs as usize,
            threads: a.threads.iter().map(|&t| t as usize).collect(),
            plan_runs: a.plan_runs as usize,
            progress: true,
        }),
        Command::Check(args) => {
            let rows = fixtures::check(&args.dir)?;
            print!("{}", fixtures::table(&rows));
            let failed = rows.iter().filter(|r| !r.pass).count();
            if failed > 0 {
                return Err(Error::check(format!("{failed} of {} fixture checks failed", rows.len())));
            }
            println!("all {} fixture checks passed", rows.len());
            Ok(())
        }
    }
}

/// `preset paper`: builds, validates through the bytes, writes JSON or postcard.
fn preset_paper(args: &PaperArgs) -> Result<()> {
    let options = PaperOptions { prior: args.p0.into(), beta: args.beta, grid: args.grid, steps: args.steps };
    let source = "preset paper";
    let s = preset::paper(&options).in_file(source)?;
    write_preset(&s, source, args.output.as_deref())
}

/// `preset fleet`: builds, validates through the bytes, writes JSON or postcard.
fn preset_fleet(args: &FleetArgs) -> Result<()> {
    let source = "preset fleet";
    let s = preset::fleet(&FleetOptions { grid: args.grid, steps: args.steps }).in_file(source)?;
    write_preset(&s, source, args.output.as_deref())
}

/// Validates a preset through the bytes and writes it as postcard (`.dao`) or JSON.
fn write_preset(s: &scenario::HostScenario, source: &str, output: Option<&Path>) -> Result<()> {
    let bytes = scenario::encode_checked(s, source)?;
    let out = Destination::of(output);
    match output.map(Format::of_path) {
        Some(Format::Postcard) => out.write(&bytes),
        _ => out.write(scenario::to_json(s)?.as_bytes()),
    }
}

/// `encode`: JSON in, validated postcard out.
fn encode(args: &EncodeArgs) -> Result<()> {
    let bytes = scenario::read_as(&args.input, Format::Json)?;
    io::write_atomic(&args.output, &bytes)
}

/// `decode`: validated postcard in, JSON out.
fn decode(args: &DecodeArgs) -> Result<()> {
    let bytes = scenario::read_as(&args.input, Format::Postcard)?;
    let s = scenario::from_postcard(&bytes).in_file(args.input.display())?;
    Destination::of(args.output.as_deref()).write(scenario::to_json(&s)?.as_bytes())
}

/// `eval`: J and the gradient at the initial or the given controls.
fn eval(args: &EvalArgs) -> Result<()> {
    let bytes = scenario::read_bytes(&args.scenario)?;
    let e = match Precision::from(args.precision) {
        Precision::F32 => evaluate::<f32>(&bytes, &args.scenario, args.controls.as_deref(), args.threads)?,
        Precision::F64 => evaluate::<f64>(&bytes, &args.scenario, args.controls.as_deref(), args.threads)?,
    };
    let text = if args.json { json_text::to_text(&e)? } else { summary(&e, &args.scenario) };
    io::write_stdout(text.as_bytes())
}

/// Loads `bytes` in precision `T` and evaluates at the initial controls or those of the file
/// `controls`.
fn evaluate<T: Real>(bytes: &[u8], scenario: &Path, controls: Option<&Path>, threads: u16) -> Result<Evaluation> {
    let mut ev = Evaluator::<T>::load(bytes).in_file(scenario.display())?;
    ev.set_threads(usize::from(threads));
    let (u, source) = controls_at(&ev, scenario, controls)?;
    ev.evaluation(&u).in_file(source)
}

/// The controls to evaluate at (the scenario's, or the file's) and the file they came from.
pub fn controls_at<T: Real>(
    ev: &Evaluator<'_, T>,
    scenario: &Path,
    controls: Option<&Path>,
) -> Result<(Box<HostControls<T>>, String)> {
    match controls {
        None => Ok((Box::new(ev.initial().clone()), scenario.display().to_string())),
        Some(path) => {
            let table = controls_file::read(path, ev.shape())?;
            let label = path.display().to_string();
            Ok((ev.controls_of(&table).in_file(&label)?, label))
        }
    }
}

/// The human summary of `eval`.
fn summary(e: &Evaluation, scenario: &Path) -> String {
    let mut out = String::new();
    let steps = e.gradient.first().map_or(0, Vec::len);
    let _ = writeln!(out, "{}: {} vehicles, {} steps, {}", scenario.display(), e.gradient.len(), steps, e.precision);
    let _ = writeln!(out, "J           = {:.10e}", e.cost);
    let _ = writeln!(out, "trace term  = {:.10e}", e.trace_term);
    let _ = writeln!(out, "effort term = {:.10e}", e.effort_term);
    let _ = writeln!(out, "gradient: norm {:.6e}, largest component {:.6e}", e.gradient_norm(), e.gradient_max());
    out
}

/// `gradcheck`: the adjoint against finite differences; a failure is exit code 1.
fn gradcheck(args: &GradcheckArgs) -> Result<()> {
    let bytes = scenario::read_bytes(&args.scenario)?;
    let precision = Precision::from(args.precision);
    let samples = args.samples as usize;
    let check = match precision {
        Precision::F32 => check_in::<f32>(&bytes, &args.scenario, samples, Rule::of(precision))?,
        Precision::F64 => check_in::<f64>(&bytes, &args.scenario, samples, Rule::of(precision))?,
    };
    io::write_stdout(check.table(precision).as_bytes())?;
    if check.passed() {
        Ok(())
    } else {
        Err(Error::check(format_args!(
            "gradcheck: {}: worst relative error {:.3e} exceeds the tolerance {:.0e} ({})",
            args.scenario.display(),
            check.worst,
            check.rule.tolerance,
            precision.name()
        )))
    }
}

fn check_in<T: Real>(bytes: &[u8], scenario: &Path, samples: usize, rule: Rule) -> Result<gradcheck::Check> {
    let label = scenario.display();
    let mut ev = Evaluator::<T>::load(bytes).in_file(&label)?;
    let mut reference = Evaluator::<f64>::load(bytes).in_file(&label)?;
    let u = Box::new(ev.initial().clone());
    gradcheck::run(&mut ev, &mut reference, &u, samples, rule).in_file(&label)
}
