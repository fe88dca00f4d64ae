//! The hot loop does not allocate: counts heap allocations during `advance` with a counting
//! global allocator (dense path: zero; sparse path: only inside faer's numeric refactorization,
//! bounded independently of the number of steps).
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use t2t_solve::problems::{brusselator1d, robertson};
use t2t_solve::{Integrator, LinearSolverKind, Options};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn advance_does_not_allocate_per_step() {
    // Dense path (Robertson to 1e11, ~1300 steps): no allocation at all.
    let s = robertson::setup();
    let mut sim = Integrator::new(
        s.problem,
        0.0,
        &s.y0,
        &s.yp0,
        Options::with_tolerances(1e-6, 1e-10),
    )
    .unwrap();
    let before = ALLOCS.load(Ordering::Relaxed);
    sim.advance(1e11).unwrap();
    let dense_allocs = ALLOCS.load(Ordering::Relaxed) - before;
    assert!(sim.stats().steps > 300, "{:?}", sim.stats());
    assert_eq!(dense_allocs, 0, "dense path allocated {dense_allocs} times");

    // Sparse path: allocations only happen inside the numeric refactorization and do not grow
    // with the number of steps.
    let s = brusselator1d::setup(200);
    let mut o = Options::with_tolerances(1e-6, 1e-8);
    o.linear_solver = LinearSolverKind::Sparse;
    let mut sim = Integrator::new(s.problem, 0.0, &s.y0, &s.yp0, o).unwrap();
    let before = ALLOCS.load(Ordering::Relaxed);
    sim.advance(10.0).unwrap();
    let sparse_allocs = ALLOCS.load(Ordering::Relaxed) - before;
    let st = sim.stats();
    eprintln!(
        "sparse: {sparse_allocs} allocations, {} steps, {} factorizations",
        st.steps, st.factorizations
    );
    assert!(
        sparse_allocs <= 8 * st.factorizations,
        "{sparse_allocs} allocations for {st:?}"
    );
}
