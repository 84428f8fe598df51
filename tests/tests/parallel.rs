//! The host's threaded, AVX2-dispatched evaluation gives the same bits as the core's sequential
//! one, for any thread count and with or without AVX2.

use dao_core::controls::Controls;
use dao_core::preset::{Prior, arc_controls, paper};
use dao_core::problem::Problem;
use dao_core::sweep::Maps;
use dao_core::workspace::Workspace;
use dao_engine::parallel::Parallel;

fn bits(c: &Controls<f32, 2, 120>) -> Vec<u32> {
    (0..2).flat_map(|v| c.vehicle(v).to_vec()).flatten().map(f32::to_bits).collect()
}

#[test]
fn thread_count_and_avx2_do_not_change_the_bits() {
    // 41 x 41 = 1,681 cells: four bands, the last one partial.
    let problem: Problem<'static, f32, 2> = paper(Prior::Sum, 0.1, 41, 120).unwrap();
    let mut u = Controls::empty();
    arc_controls(120, &mut u).unwrap();
    let mut g_seq = Controls::empty();
    let mut map_seq = vec![0.0f32; 1681];
    let mut ws = Box::new(Workspace::<f32, 2, 120, 8>::new());
    let maps = Maps { forecast: None, sensitivity: Some(&mut map_seq) };
    let seq = ws.gradient(&problem, &u, &mut g_seq, maps).unwrap();
    for threads in [1, 2, 3] {
        for avx2 in [false, true] {
            let mut par = Parallel::<f32, dao_core::storage::Fixed<2, 120>, 8>::new(threads);
            par.set_avx2(avx2);
            let mut g = Controls::empty();
            let mut map = vec![0.0f32; 1681];
            let maps = Maps { forecast: None, sensitivity: Some(&mut map) };
            let c = par.run(&problem, &u, Some(&mut g), maps).unwrap();
            assert_eq!(c.total.to_bits(), seq.total.to_bits(), "threads {threads}, avx2 {avx2}");
            assert_eq!(bits(&g), bits(&g_seq), "threads {threads}, avx2 {avx2}");
            assert!(map.iter().zip(&map_seq).all(|(a, b)| a.to_bits() == b.to_bits()));
            let j = par.run(&problem, &u, None, Maps::default()).unwrap();
            assert_eq!(j.total.to_bits(), seq.total.to_bits());
        }
    }
}

/// Changing the thread count of an engine in place (more sweeps, then fewer) keeps the bits.
#[test]
fn set_threads_keeps_the_bits() {
    let problem: Problem<'static, f32, 2> = paper(Prior::Sum, 0.1, 41, 120).unwrap();
    let mut u = Controls::empty();
    arc_controls(120, &mut u).unwrap();
    let mut par = Parallel::<f32, dao_core::storage::Fixed<2, 120>, 8>::new(1);
    let mut g_one = Controls::empty();
    let one = par.run(&problem, &u, Some(&mut g_one), Maps::default()).unwrap();
    for threads in [3, 2, 1, 0] {
        par.set_threads(threads);
        assert_eq!(par.threads(), threads.max(1));
        let mut g = Controls::empty();
        let c = par.run(&problem, &u, Some(&mut g), Maps::default()).unwrap();
        assert_eq!(c.total.to_bits(), one.total.to_bits(), "threads {threads}");
        assert_eq!(bits(&g), bits(&g_one), "threads {threads}");
    }
}

/// A budget lent to the threaded evaluation: when it never fires the bits are those of the
/// sequential evaluation (and this thread polls before each band it takes but band 0: every
/// band but one on one thread, fewer on more); when it fires at its first poll the evaluation
/// stops with `Interrupted` and leaves the gradient as it was (on more threads the workers may
/// have taken every band before this thread polled: then the evaluation is whole).
#[test]
fn a_budget_stops_the_threaded_evaluation_between_bands() {
    use dao_core::Error;
    let problem: Problem<'static, f32, 2> = paper(Prior::Sum, 0.1, 41, 120).unwrap();
    let mut u = Controls::empty();
    arc_controls(120, &mut u).unwrap();
    let mut ws = Box::new(Workspace::<f32, 2, 120, 8>::new());
    let mut g_seq = Controls::empty();
    let seq = ws.gradient(&problem, &u, &mut g_seq, Maps::default()).unwrap();
    for threads in [1, 2, 3] {
        let mut par = Parallel::<f32, dao_core::storage::Fixed<2, 120>, 8>::new(threads);
        let mut polls = 0;
        let mut never = || {
            polls += 1;
            false
        };
        let mut g = Controls::empty();
        let c = par.run_within(&problem, &u, Some(&mut g), Maps::default(), &mut never).unwrap();
        assert_eq!(c.total.to_bits(), seq.total.to_bits(), "threads {threads}");
        assert_eq!(bits(&g), bits(&g_seq), "threads {threads}");
        let bands = 1681usize.div_ceil(dao_core::sweep::BAND_CELLS);
        assert_eq!(bands, 4);
        if threads == 1 {
            assert_eq!(polls, bands - 1);
        } else {
            assert!(polls < bands, "threads {threads}: {polls} polls");
        }

        let mut g = Controls::empty();
        let mut polls = 0;
        let mut at_once = || {
            polls += 1;
            true
        };
        match par.run_within(&problem, &u, Some(&mut g), Maps::default(), &mut at_once) {
            Err(e) => {
                assert!(matches!(e, Error::Interrupted { bands: 4, .. }), "threads {threads}: {e:?}");
                assert_eq!(polls, 1, "threads {threads}");
                assert_eq!(g.vehicles(), 0, "an interrupted evaluation leaves the gradient alone");
            }
            Ok(c) => {
                assert!(threads > 1 && polls == 0, "threads {threads}: {polls} polls, not interrupted");
                assert_eq!(c.total.to_bits(), seq.total.to_bits());
            }
        }
    }
}
