//! A fixed team of threads for the time-step loop, synchronised by spin-then-park barriers.
//!
//! Why not rayon's fork-join for every pass: a step is three short passes (a few hundred
//! microseconds each on 10^4 particles), and rayon parks idle workers after a few
//! microseconds. Waking a parked worker costs a futex wake-up, which on a virtual machine
//! (idle vCPUs halt) was measured at about 100 us per pass, a quarter of the step on two
//! threads. The team instead keeps one thread per particle range for a whole segment of steps
//! (until the next neighbour-list rebuild); between passes a waiting thread spins, yielding
//! its core between checks after [`YIELD_AFTER`], and parks only after [`SPIN`], like the
//! active wait of MPI or OpenMP runtimes. A short spin is not enough on a shared host: with
//! parking after 0.2 ms or 1 ms, 8-45 % of the waits of the benchmark chute parked (a vCPU
//! stalled by the host for longer) and each park cost a slow wake-up of the halted vCPU: 3,000
//! steps took 5.1-12.9 s on two threads instead of 5.2-5.5 s with the long spin, which parks
//! in fewer than 5 of 10,500 waits. The yields keep an oversubscribed machine usable.
//!
//! The barrier is also the memory fence between passes: every write a thread makes before
//! [`Barrier::wait`] is visible to every thread after it (the arrival counter is a
//! release/acquire read-modify-write chain, the generation counter is published with release
//! and read with acquire).

// The one place besides `System`'s step passes that uses `unsafe`: see `Shared`.
#![allow(unsafe_code)]

use std::marker::PhantomData;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

/// How long a waiting thread spins (and yields) before it parks.
pub(crate) const SPIN: Duration = Duration::from_millis(20);

/// After this long a waiting thread yields its core between checks.
pub(crate) const YIELD_AFTER: Duration = Duration::from_micros(50);

/// A reusable barrier for a fixed number of threads.
#[derive(Debug)]
pub(crate) struct Barrier {
    n: usize,
    arrived: AtomicUsize,
    generation: AtomicUsize,
    sleepers: AtomicUsize,
    poisoned: AtomicBool,
    lock: Mutex<()>,
    cv: Condvar,
}

impl Barrier {
    /// A barrier for `n >= 1` threads.
    pub fn new(n: usize) -> Self {
        Self {
            n: n.max(1),
            arrived: AtomicUsize::new(0),
            generation: AtomicUsize::new(0),
            sleepers: AtomicUsize::new(0),
            poisoned: AtomicBool::new(false),
            lock: Mutex::new(()),
            cv: Condvar::new(),
        }
    }

    /// Marks the barrier broken (a member thread is unwinding): every waiting and every
    /// later call of [`Barrier::wait`] panics instead of waiting for the lost thread forever.
    pub fn poison(&self) {
        self.poisoned.store(true, Ordering::SeqCst);
        let _g = self.lock.lock().unwrap_or_else(|e| e.into_inner());
        self.cv.notify_all();
    }

    fn check_poison(&self) {
        if self.poisoned.load(Ordering::SeqCst) {
            panic!("another thread of the DEM step team panicked");
        }
    }

    /// Blocks until all `n` threads have called `wait` for this generation.
    ///
    /// # Panics
    /// If the barrier is poisoned (see [`Barrier::poison`]).
    pub fn wait(&self) {
        if self.n == 1 {
            return;
        }
        let seen = self.generation.load(Ordering::SeqCst);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == self.n {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::SeqCst);
            if self.sleepers.load(Ordering::SeqCst) > 0 {
                let _g = self.lock.lock().unwrap_or_else(|e| e.into_inner());
                self.cv.notify_all();
            }
            return;
        }
        let start = Instant::now();
        let mut spins = 0u32;
        while self.generation.load(Ordering::Acquire) == seen {
            std::hint::spin_loop();
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(256) {
                self.check_poison();
                let waited = start.elapsed();
                if waited > SPIN {
                    let mut g = self.lock.lock().unwrap_or_else(|e| e.into_inner());
                    self.sleepers.fetch_add(1, Ordering::SeqCst);
                    while self.generation.load(Ordering::SeqCst) == seen
                        && !self.poisoned.load(Ordering::SeqCst)
                    {
                        g = self.cv.wait(g).unwrap_or_else(|e| e.into_inner());
                    }
                    self.sleepers.fetch_sub(1, Ordering::SeqCst);
                    drop(g);
                    if self.generation.load(Ordering::SeqCst) == seen {
                        self.check_poison();
                    }
                    return;
                }
                if waited > YIELD_AFTER {
                    std::thread::yield_now();
                }
            }
        }
    }
}

/// Poisons its barrier if dropped while the thread unwinds (hold one per team thread).
pub(crate) struct PoisonOnPanic<'a>(pub &'a Barrier);

impl Drop for PoisonOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.poison();
        }
    }
}

/// A slice shared by the team whose parts are written by different threads in different
/// passes. It hands out references only through `unsafe` methods whose callers promise the
/// pass discipline of `System`'s step: within one pass (between two barriers) an element is
/// either only read (by any thread) or only accessed by the one thread that owns its range.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Shared<'a, T> {
    ptr: *mut T,
    len: usize,
    _borrow: PhantomData<&'a mut [T]>,
}

// SAFETY: `Shared` is a pointer and a length; all access goes through the unsafe methods
// below, whose contract (disjoint writes, no concurrent read of a written element, barriers
// between passes) is what makes sending it to and sharing it between threads sound.
unsafe impl<T: Send> Send for Shared<'_, T> {}
// SAFETY: as above.
unsafe impl<T: Send + Sync> Sync for Shared<'_, T> {}

impl<'a, T> Shared<'a, T> {
    /// Wraps `v`, holding its mutable borrow for `'a`.
    pub fn new(v: &'a mut [T]) -> Self {
        Self {
            ptr: v.as_mut_ptr(),
            len: v.len(),
            _borrow: PhantomData,
        }
    }

    /// The elements `a..b`, mutably.
    ///
    /// # Safety
    /// No other thread accesses `a..b` until the caller's next barrier, and the underlying
    /// slice is alive and not otherwise borrowed for that time.
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn range_mut(&self, a: usize, b: usize) -> &mut [T] {
        assert!(a <= b && b <= self.len, "range {a}..{b} of {}", self.len);
        // SAFETY: in bounds (checked); exclusivity is the caller's promise.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(a), b - a) }
    }

    /// Element `k`, mutably.
    ///
    /// # Safety
    /// As [`Shared::range_mut`] for the one element `k`.
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn get_mut(&self, k: usize) -> &mut T {
        assert!(k < self.len, "element {k} of {}", self.len);
        // SAFETY: in bounds (checked); exclusivity is the caller's promise.
        unsafe { &mut *self.ptr.add(k) }
    }

    /// All elements, read-only.
    ///
    /// # Safety
    /// No thread writes any element until the caller's next barrier, and the underlying
    /// slice is alive and not otherwise mutably borrowed for that time.
    pub unsafe fn all(&self) -> &[T] {
        // SAFETY: the pointer and length come from a live slice; no writer is the caller's
        // promise.
        unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Many generations with unequal work: no thread passes a barrier early.
    #[test]
    fn barrier_orders_generations() {
        let n = 3;
        let b = Barrier::new(n);
        let counter = AtomicUsize::new(0);
        std::thread::scope(|s| {
            for t in 0..n {
                let (b, counter) = (&b, &counter);
                s.spawn(move || {
                    for round in 0..2000 {
                        if (round + t) % 7 == 0 {
                            std::thread::sleep(Duration::from_micros(300));
                        }
                        counter.fetch_add(1, Ordering::SeqCst);
                        b.wait();
                        assert!(counter.load(Ordering::SeqCst) >= (round + 1) * n);
                        b.wait();
                    }
                });
            }
        });
        assert_eq!(counter.load(Ordering::SeqCst), 2000 * n);
    }

    /// A thread that panics makes the others panic too instead of leaving them waiting.
    #[test]
    fn a_panicking_member_does_not_hang_the_team() {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let r = std::panic::catch_unwind(|| {
                let b = Barrier::new(3);
                std::thread::scope(|s| {
                    for t in 0..3 {
                        let b = &b;
                        s.spawn(move || {
                            let _guard = PoisonOnPanic(b);
                            b.wait();
                            if t == 1 {
                                // a long wait first, so the others park
                                std::thread::sleep(SPIN * 2);
                                panic!("member {t} fails");
                            }
                            b.wait();
                        });
                    }
                });
            });
            let _ = tx.send(r.is_err());
        });
        let panicked = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("the team hung after a member panicked");
        assert!(panicked, "the scope must report the panic");
    }
}
