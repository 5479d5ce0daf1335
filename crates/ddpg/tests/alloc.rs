//! `update` (DDPG and TD3) and `act_into` allocate nothing after the first update (counted by a
//! global allocator).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use ddpg::{Ddpg, DdpgParams, Td3, Td3Params};
use rand::RngExt;
use rl_core::rng::RlRng;
use rl_core::rng::stream;
use rl_core::{Agent, Mode, Transition};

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

/// `act_into` of an agent.
type ActInto<A> = fn(&mut A, &[f32], Mode, &mut dyn rl_core::Rng, &mut [f32]) -> Result<(), ddpg::DdpgError>;

/// For each of [`SHAPES`]: an agent from `make(hidden, state_dim, action_dim, rng)` (rng
/// `stream(seed, "x")`), its replay filled and one update done; then 20 updates, each followed by an
/// Explore `act_into`, must not allocate (`what` names them). Returns, per shape, how many of those
/// updates trained the actor.
fn quiet_updates<A: Agent>(
    what: &str,
    seed: u64,
    make: impl Fn(Vec<usize>, usize, usize, &mut RlRng) -> A,
    act_into: ActInto<A>,
) -> Vec<usize> {
    let mut trained_actor = Vec::new();
    for (s, a, hidden) in SHAPES {
        let mut rng = stream(seed, "x");
        let mut agent = make(hidden.to_vec(), s, a, &mut rng);
        fill(&mut agent, &mut rng);
        agent.update(&mut rng).unwrap().unwrap();
        let mut out = vec![0.0; a];
        let st = vec![0.5; s];
        let before = allocations();
        let mut with_actor = 0;
        for _ in 0..20 {
            with_actor += usize::from(agent.update(&mut rng).unwrap().unwrap().policy_loss.is_some());
            act_into(&mut agent, &st, Mode::Explore, &mut rng, &mut out).unwrap();
        }
        assert_eq!(allocations() - before, 0, "allocations in {what} ({s}, {a})");
        trained_actor.push(with_actor);
    }
    trained_actor
}

#[test]
fn update_does_not_allocate_after_the_first_call() {
    // The counter sees this thread's allocations.
    let before = allocations();
    let probe = std::hint::black_box(vec![1u8; 10]);
    assert!(allocations() > before && probe.len() == 10);
    let p = |h| DdpgParams::default().hidden(h).replay_capacity(1000).warmup_steps(0).check().unwrap();
    quiet_updates("update/act_into", 1, |h, s, a, rng| Ddpg::new(p(h), s, a, rng).unwrap(), Ddpg::act_into);
}

#[test]
fn td3_update_does_not_allocate_after_the_first_call() {
    let p = |h| Td3Params::default().hidden(h).replay_capacity(1000).warmup_steps(0).check().unwrap();
    // The first call is a critic-only update; the second the first with the actor.
    let with_actor = quiet_updates(
        "TD3 update/act_into",
        2,
        |h, s, a, rng| Td3::new(p(h), s, a, rng).unwrap(),
        Td3::act_into,
    );
    assert_eq!(with_actor, [10, 10]);
}
