//! `update` allocates nothing after its first call (counted by a global allocator).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use ddpg::{Ddpg, DdpgParams};
use rand::RngExt;
use rl_core::rng::stream;
use rl_core::{Agent, Transition};

struct Counting;

thread_local! {
    // Per thread: the test harness's own threads allocate concurrently (output capture, timers).
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

fn allocations() -> usize {
    ALLOCS.with(Cell::get)
}

// SAFETY: forwards to the system allocator, only counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn update_does_not_allocate_after_the_first_call() {
    // The counter sees this thread's allocations.
    let before = allocations();
    let probe = std::hint::black_box(vec![1u8; 10]);
    assert!(allocations() > before && probe.len() == 10);
    for (s, a, hidden) in [(10, 1, vec![64, 64]), (29, 3, vec![300, 600])] {
        let p = DdpgParams::default().hidden(hidden).replay_capacity(1000).warmup_steps(0).check().unwrap();
        let mut rng = stream(1, "x");
        let mut agent = Ddpg::new(p, s, a, &mut rng).unwrap();
        for _ in 0..100 {
            let st: Vec<f32> = (0..s).map(|_| rng.random()).collect();
            let ac: Vec<f32> = (0..a).map(|_| rng.random()).collect();
            let t = Transition {
                state: &st,
                action: &ac,
                reward: f64::from(rng.random::<f32>()),
                next_state: &st,
                terminated: false,
            };
            agent.observe(t).unwrap();
        }
        agent.update(&mut rng).unwrap().unwrap();
        let mut out = vec![0.0; a];
        let st = vec![0.5; s];
        let before = allocations();
        for _ in 0..20 {
            agent.update(&mut rng).unwrap().unwrap();
            agent.act_into(&st, rl_core::Mode::Explore, &mut rng, &mut out).unwrap();
        }
        assert_eq!(allocations() - before, 0, "allocations in update/act_into ({s}, {a})");
    }
}
