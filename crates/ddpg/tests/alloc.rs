//! `update` (DDPG and TD3) and `act_into` allocate nothing after the first update (counted by a
//! global allocator).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use ddpg::{Ddpg, DdpgParams, Td3, Td3Params};
use rand::RngExt;
use rl_core::rng::RlRng;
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

/// Fills the replay with 100 random transitions.
fn fill(agent: &mut dyn Agent, rng: &mut RlRng) {
    let (s, a) = (agent.state_dim(), agent.action_dim());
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
}

const SHAPES: [(usize, usize, [usize; 2]); 2] = [(10, 1, [64, 64]), (29, 3, [300, 600])];

#[test]
fn update_does_not_allocate_after_the_first_call() {
    // The counter sees this thread's allocations.
    let before = allocations();
    let probe = std::hint::black_box(vec![1u8; 10]);
    assert!(allocations() > before && probe.len() == 10);
    for (s, a, hidden) in SHAPES {
        let p = DdpgParams::default().hidden(hidden.to_vec()).replay_capacity(1000).warmup_steps(0);
        let mut rng = stream(1, "x");
        let mut agent = Ddpg::new(p.check().unwrap(), s, a, &mut rng).unwrap();
        fill(&mut agent, &mut rng);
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

#[test]
fn td3_update_does_not_allocate_after_the_first_call() {
    for (s, a, hidden) in SHAPES {
        let p = Td3Params::default().hidden(hidden.to_vec()).replay_capacity(1000).warmup_steps(0);
        let mut rng = stream(2, "x");
        let mut agent = Td3::new(p.check().unwrap(), s, a, &mut rng).unwrap();
        fill(&mut agent, &mut rng);
        // The first call is a critic-only update; the second the first with the actor.
        agent.update(&mut rng).unwrap().unwrap();
        let mut out = vec![0.0; a];
        let st = vec![0.5; s];
        let before = allocations();
        let mut with_actor = 0;
        for _ in 0..20 {
            with_actor += usize::from(agent.update(&mut rng).unwrap().unwrap().policy_loss.is_some());
            agent.act_into(&st, rl_core::Mode::Explore, &mut rng, &mut out).unwrap();
        }
        assert_eq!(with_actor, 10);
        assert_eq!(allocations() - before, 0, "allocations in TD3 update/act_into ({s}, {a})");
    }
}
