#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

mod progress;

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

pub use progress::Bar;
use progress::Progress;

/// A job as the pool shows it: its label and how many steps its bar counts to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Job {
    /// Shown beside the job's bar.
    pub label: String,
    /// Steps the job reports progress in.
    pub steps: u64,
}

/// Runs `work(index, worker, bar)` for every job on `threads` worker threads (at least one, at most
/// one per job). Workers take the jobs in order, each the next one not taken; none takes a new job
/// once `stop` is set. With `show`, each job has a progress bar under a total bar on a terminal (on
/// a redirected stderr, [`Bar::line`] prints plain lines instead). Returns each job's result, or
/// `None` for a job that was never started.
pub fn run<R: Send>(
    jobs: &[Job],
    threads: usize,
    stop: &AtomicBool,
    show: bool,
    work: impl Fn(usize, usize, &Bar) -> R + Sync,
) -> Vec<Option<R>> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..jobs.len()).map(|_| None).collect());
    let bars = Progress::new(show, jobs.len());
    std::thread::scope(|s| {
        for worker in 0..threads.max(1).min(jobs.len()) {
            let (next, results, bars, work) = (&next, &results, &bars, &work);
            s.spawn(move || {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= jobs.len() || stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let bar = bars.start(&jobs[i].label, jobs[i].steps);
                    let r = work(i, worker, &bar);
                    if let Ok(mut g) = results.lock() {
                        g[i] = Some(r);
                    }
                }
            });
        }
    });
    results.into_inner().unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jobs(n: usize) -> Vec<Job> {
        (0..n).map(|i| Job { label: format!("job {i}"), steps: 10 }).collect()
    }

    #[test]
    fn every_job_runs_once_whatever_the_thread_count() {
        for threads in [0, 1, 2, 5, 20] {
            let out = run(&jobs(7), threads, &AtomicBool::new(false), false, |i, w, bar| {
                bar.set(10);
                bar.finish("done");
                assert!(w < threads.max(1));
                i * i
            });
            let want: Vec<Option<usize>> = (0..7).map(|i| Some(i * i)).collect();
            assert_eq!(out, want, "{threads} threads");
        }
    }

    #[test]
    fn a_stop_leaves_the_jobs_not_taken_unstarted() {
        let stop = AtomicBool::new(false);
        // One worker: job 2 sets the stop, so jobs 3.. are never taken.
        let out = run(&jobs(6), 1, &stop, false, |i, _, _| {
            if i == 2 {
                stop.store(true, Ordering::SeqCst);
            }
            i
        });
        assert_eq!(out, [Some(0), Some(1), Some(2), None, None, None]);
        assert!(run(&jobs(0), 4, &AtomicBool::new(false), false, |i, _, _| i).is_empty());
    }
}
