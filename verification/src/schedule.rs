//! How a plan's jobs share the pool's threads: each thread takes the next job not yet begun as
//! soon as it finishes one, the jobs begun in a fixed order, the longest first. Rayon's split
//! of a slice in halves hands each thread its half up front: with the suite's four jobs, one
//! thread ran DS1 then DS2 while the other ran DS3 then the transient and then sat idle
//! (benches/RESULTS.md, the test suite's time). Where the jobs run changes none of their results: each job's arithmetic does not
//! depend on the number of threads it is given.

use std::sync::atomic::{AtomicUsize, Ordering};

/// The order to begin `costs.len()` jobs in: the first `leading` in their own order, then the
/// rest by decreasing cost (equal costs in their own order).
pub fn longest_first(costs: &[f64], leading: usize) -> Vec<usize> {
    let leading = leading.min(costs.len());
    let mut rest: Vec<usize> = (leading..costs.len()).collect();
    // `total_cmp` orders a positive NaN above every number: an unknown cost goes first.
    rest.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]));
    (0..leading).chain(rest).collect()
}

/// `work(k)` for every job `k < costs.len()`, one job at a time on each thread of the current
/// pool, the jobs begun in [`longest_first`]'s order and each thread taking the next as it
/// finishes one; the results in the order of `k`.
pub fn run_longest_first<R: Send>(
    costs: &[f64],
    leading: usize,
    work: &(dyn Fn(usize) -> R + Sync),
) -> Vec<R> {
    let order = longest_first(costs, leading);
    let next = AtomicUsize::new(0);
    let per_thread: Vec<Vec<(usize, R)>> = rayon::broadcast(|_| {
        let mut done = Vec::new();
        while let Some(&k) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
            done.push((k, work(k)));
        }
        done
    });
    let mut all: Vec<(usize, R)> = per_thread.into_iter().flatten().collect();
    all.sort_by_key(|&(k, _)| k);
    all.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;
    use std::time::{Duration, Instant};

    #[test]
    fn the_leading_jobs_first_then_the_longest() {
        assert_eq!(
            longest_first(&[1.0, 5.0, 2.0, 9.0, 2.0], 1),
            [0, 3, 1, 2, 4]
        );
        assert_eq!(longest_first(&[1.0, 5.0, 2.0], 0), [1, 2, 0]);
        assert_eq!(longest_first(&[1.0, 5.0], 7), [0, 1]);
        assert_eq!(longest_first(&[1.0, f64::NAN, 3.0], 0), [1, 2, 0]);
        assert!(longest_first(&[], 0).is_empty());
    }

    /// Every job runs once whatever the threads, its result at its place; on one thread the jobs
    /// run longest first.
    #[test]
    fn each_job_once_its_result_in_place() {
        let costs = [4.0, 2.0, 1.0, 5.0, 3.0];
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let begun = Mutex::new(Vec::new());
            let results = pool.install(|| {
                run_longest_first(&costs, 0, &|k| {
                    begun.lock().unwrap().push(k);
                    10 * k
                })
            });
            assert_eq!(results, [0, 10, 20, 30, 40], "{threads} threads");
            let mut begun = begun.into_inner().unwrap();
            if threads == 1 {
                assert_eq!(begun, [3, 0, 4, 1, 2]);
            }
            begun.sort_unstable();
            assert_eq!(begun, [0, 1, 2, 3, 4]);
        }
    }

    /// The suite's four jobs (the times the findings' runs took, scaled down: DS2 the longest,
    /// then DS1, DS3 and the transient) on two threads end when the slower pair does, DS1 and
    /// DS3 one after the other: 344 units, where rayon's halves (DS1 then DS2 on one thread)
    /// take 379. Waking late can only add time: below 379 is the schedule, 35 units (140 ms) of
    /// margin for the wake-ups.
    #[test]
    fn two_threads_end_with_the_slower_pair() {
        let unit = Duration::from_millis(4);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let costs = [175.0, 204.0, 169.0, 83.0];
        assert_eq!(longest_first(&costs, 0), [1, 0, 2, 3]);
        let start = Instant::now();
        pool.install(|| {
            run_longest_first(&costs, 0, &|k| std::thread::sleep(unit.mul_f64(costs[k])))
        });
        let took = start.elapsed().as_secs_f64() / unit.as_secs_f64();
        assert!((344.0..379.0).contains(&took), "{took} units");
    }
}
