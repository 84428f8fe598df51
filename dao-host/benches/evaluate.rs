//! One evaluation of the paper example (101 x 101 cells, K = F = 300, two vehicles, bumps prior,
//! beta = 0.1, arc controls): `J` alone and `J` with its gradient, in f32 and f64, through the
//! core's portable sequential path and through the host's dispatching path (AVX2 when present)
//! on one and two threads.

use criterion::{Criterion, criterion_group, criterion_main};
use dao_core::Real;
use dao_core::controls::Controls;
use dao_core::preset::{Prior, arc_controls, paper};
use dao_core::problem::Problem;
use dao_core::sweep::Maps;
use dao_core::workspace::Workspace;
use dao_engine::parallel::Parallel;

fn bench_precision<T: Real>(c: &mut Criterion) {
    let problem: Problem<'static, T, 2> = paper(Prior::Bumps, T::of_f64(0.1), 101, 300).expect("paper preset");
    let mut ws = Box::new(Workspace::<T, 2, 300, 8>::new());
    let mut u = Controls::empty();
    arc_controls(300, &mut u).expect("arc controls");
    let mut g = Controls::empty();
    let name = T::NAME;
    c.bench_function(&format!("{name} J core"), |b| b.iter(|| ws.evaluate(&problem, &u, Maps::default()).expect("J")));
    c.bench_function(&format!("{name} J+gradient core"), |b| {
        b.iter(|| ws.gradient(&problem, &u, &mut g, Maps::default()).expect("gradient"))
    });
    for threads in [1, 2] {
        let mut par = Parallel::<T, dao_core::storage::Fixed<2, 300>, 8>::new(threads);
        let simd = if par.uses_avx2() { "avx2" } else { "baseline" };
        c.bench_function(&format!("{name} J host {simd} {threads} thread(s)"), |b| {
            b.iter(|| par.run(&problem, &u, None, Maps::default()).expect("J"))
        });
        c.bench_function(&format!("{name} J+gradient host {simd} {threads} thread(s)"), |b| {
            b.iter(|| par.run(&problem, &u, Some(&mut g), Maps::default()).expect("gradient"))
        });
    }
}

fn benches(c: &mut Criterion) {
    bench_precision::<f32>(c);
    bench_precision::<f64>(c);
}

criterion_group! { name = group; config = Criterion::default().sample_size(20); targets = benches }
criterion_main!(group);
