//! `FuzzyArtValidParams::max_bytes` against the bytes a network really allocates — growing to
//! `max_categories`, learning past it, its state saved and loaded into a fresh network — measured
//! by a counting global allocator (per thread).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::num::NonZeroUsize;

use fuzzy_art::{FuzzyArt, FuzzyArtParams};
use rand::RngExt;
use rl_core::Persist;

struct Counting;

thread_local! {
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

#[test]
fn max_bytes_bounds_what_a_network_allocates_and_is_close() {
    let file = std::env::temp_dir().join(format!("fuzzy-art-memory-{}.bin", std::process::id()));
    for (d, max) in [(9, 100), (2, 1000), (29, 600), (1, 3), (12, 4096)] {
        let p = FuzzyArtParams::<f32>::default()
            .vigilance(0.999)
            .max_categories(NonZeroUsize::new(max))
            .check()
            .unwrap();
        let estimate = p.max_bytes(d).unwrap();
        let (f, inputs) = (file.clone(), 2 * max + 50);
        let (measured, categories) = std::thread::spawn(move || {
            let mut rng = rl_core::rng::stream(d as u64, "inputs");
            let mut x = vec![0.0f32; d];
            let (start, categories) = (NOW.with(Cell::get), std::cell::Cell::new(0));
            PEAK.with(|p| p.set(start));
            {
                let mut art = FuzzyArt::<f32>::new(p, d).unwrap();
                for _ in 0..inputs {
                    x.iter_mut().for_each(|v| *v = rng.random());
                    art.learn(&x).unwrap();
                }
                categories.set(art.n_categories());
                let mut w = std::io::BufWriter::new(std::fs::File::create(&f).unwrap());
                art.save_state(&mut w).unwrap();
            }
            let mut fresh = FuzzyArt::<f32>::new(p, d).unwrap();
            fresh.load_state(&mut std::io::BufReader::new(std::fs::File::open(&f).unwrap())).unwrap();
            assert_eq!(fresh.n_categories(), categories.get());
            drop(fresh);
            ((PEAK.with(Cell::get) - start) as u64, categories.get())
        })
        .join()
        .unwrap();
        let what = format!("d = {d}, max_categories = {max} ({categories} reached)");
        assert_eq!(categories, max, "{what}");
        // The bound, exactly, besides the 8 KiB buffer of this test's file (one at a time).
        assert_eq!(measured, estimate + (8 << 10), "{what}: measured {measured}, estimate {estimate}");
    }
    let _ = std::fs::remove_file(&file);
}
