//! The memory estimate (`[agent.ddpg]` / `[agent.td3]` builders' `memory`) against the bytes the
//! agents really allocate over a run — built, the replay filled past its capacity, updates, a
//! checkpoint, a model saved and loaded — measured by a counting global allocator (per thread).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use ddpg::{DdpgParams, Td3Params};
use rand::RngExt;
use rl_core::memory::Bytes;
use rl_core::rng::stream;
use rl_core::{Agent, Mode, Transition};

struct Counting;

thread_local! {
    // Per thread: the harness's own threads allocate concurrently.
    static NOW: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn add(bytes: isize) {
    let _ = NOW.try_with(|n| {
        n.set(n.get() + bytes);
        let _ = PEAK.try_with(|p| p.set(p.get().max(n.get())));
    });
}

// SAFETY: forwards to the system allocator, only counting bytes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        add(layout.size() as isize);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        add(layout.size() as isize);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        add(-(layout.size() as isize));
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        add(new_size as isize - layout.size() as isize);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The peak bytes allocated on this thread while `f` runs, above what was allocated before.
fn peak_of(f: impl FnOnce()) -> u64 {
    let start = NOW.with(Cell::get);
    PEAK.with(|p| p.set(start));
    f();
    (PEAK.with(Cell::get) - start) as u64
}

/// A whole run of `agent`: the replay filled past its capacity, updates, a checkpoint, a model
/// saved and loaded.
fn exercise(mut agent: Box<dyn Agent>, capacity: usize, dir: &std::path::Path) {
    let (s, a) = (agent.state_dim(), agent.action_dim());
    let mut rng = stream(3, "memory");
    let mut state = vec![0.5; s];
    for _ in 0..capacity + 50 {
        let action = agent.act(&state, Mode::Explore, &mut rng).unwrap();
        let next: Vec<f32> = (0..s).map(|_| rng.random()).collect();
        let t =
            Transition { state: &state, action: &action, reward: 0.5, next_state: &next, terminated: false };
        agent.observe(t).unwrap();
        state = next;
    }
    for _ in 0..5 {
        agent.update(&mut rng).unwrap().unwrap();
    }
    assert_eq!(a, agent.act(&state, Mode::Greedy, &mut rng).unwrap().len());
    agent.save_state(&mut std::io::sink()).unwrap();
    agent.save(dir).unwrap();
    agent.load(dir).unwrap();
}

#[test]
fn the_estimate_bounds_what_an_agent_allocates_and_is_close() {
    let dir = std::env::temp_dir().join(format!("ddpg-memory-{}", std::process::id()));
    // (state, action, hidden, batch, capacity): replay-heavy, network-heavy, batch-heavy.
    let shapes =
        [(18, 2, vec![64, 64], 64, 20_000), (29, 3, vec![300, 600], 32, 500), (10, 1, vec![32], 256, 2000)];
    for (s, a, hidden, batch, capacity) in shapes {
        for td3 in [false, true] {
            let shared = |p: DdpgParams| p.hidden(hidden.clone()).batch_size(batch).replay_capacity(capacity);
            let builder = if td3 {
                let t = Td3Params {
                    hidden: hidden.clone(),
                    batch_size: batch,
                    replay_capacity: capacity,
                    ..Td3Params::default()
                };
                ddpg::experiment::build_td3(Td3Params { warmup_steps: 10, ..t }).unwrap()
            } else {
                ddpg::experiment::build_ddpg(shared(DdpgParams::default()).warmup_steps(10)).unwrap()
            };
            let estimate: Bytes = builder.memory(s, a).iter().map(|n| n.bytes()).sum();
            // On a fresh thread, as a runner's job: its matmul scratch is allocated by the run.
            let (b, d) = (builder.clone(), dir.clone());
            let measured = std::thread::spawn(move || {
                peak_of(|| exercise(b.build(s, a, &mut stream(1, "init")).unwrap(), capacity, &d))
            })
            .join()
            .unwrap();
            let what = format!(
                "td3 {td3}, state {s}, action {a}, hidden {hidden:?}, batch {batch}, capacity {capacity}"
            );
            // An upper bound (up to this test's own few hundred bytes of vectors and paths) …
            assert!(measured <= estimate.0 + 4096, "{what}: measured {measured} > estimate {}", estimate.0);
            // … and a close one: over by at most the checkpoint's 256 KiB buffer (counted as if it
            // were alive while a model is saved) and the model files' metadata allowance.
            let over = estimate.0.saturating_sub(measured);
            assert!(over <= 300 << 10, "{what}: estimate {} ≫ measured {measured}", estimate.0);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_agent_whose_replay_cannot_be_reserved_is_an_error_not_an_abort() {
    for td3 in [false, true] {
        let builder = if td3 {
            ddpg::experiment::build_td3(Td3Params { replay_capacity: 1 << 60, ..Td3Params::default() })
        } else {
            ddpg::experiment::build_ddpg(DdpgParams::default().replay_capacity(1 << 60))
        }
        .unwrap();
        let e = builder.build(10, 2, &mut stream(1, "init")).err().unwrap().to_string();
        assert!(e.contains("replay buffer: cannot reserve "), "{e}");
        let replay = &builder.memory(10, 2)[0];
        assert_eq!((replay.key.as_str(), replay.bytes()), ("replay_capacity", Bytes(u64::MAX)));
    }
}
