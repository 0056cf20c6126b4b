//! Spatial domain decomposition: one [`System`](crate::System) over several ranks (MPI
//! processes with the feature `mpi`, see [`mpi`](self)), each running its own thread team.
//!
//! | file | part |
//! | --- | --- |
//! | `layout.rs` | [`ProcGrid`] (chosen like LAMMPS `processors * * 1`, or given), [`Layout`]: ownership, halo selection with periodic images |
//! | `record.rs` | the word encoding of spheres and pair histories in messages |
//! | `driver.rs` | [`Decomposed`]: the step loop, ghost updates, migration, gathering, checkpoints |
//! | `mpi.rs` | [`MpiComm`](crate::parallel::MpiComm): the transport over MPI (feature `mpi`) |
//!
//! Scheme ("newton off", no reverse communication): rank `r` owns the spheres whose
//! positions at the last list build lie in its sub-domain and holds a ghost copy of every
//! sphere within the halo width `2 r_max + skin` of it. Its local system (owned and ghosts,
//! ordered by global id) computes every pair, so a pair across ranks is computed on both,
//! with the same operands in the same orientation (lower id first); the force on an owned
//! sphere is summed over its partners in id order, as the serial engine does with spatial
//! reordering off. After each step the owners send the ghosts' velocities, forces and
//! torques; the drift of a ghost is then the owner's bit for bit, so positions never travel
//! between list builds. The rebuild is decided on the largest displacement of all ranks (one
//! reduction per step); at a rebuild spheres migrate to their new owners with their plane and
//! mesh histories, each pair history goes to the owners of both spheres, and the ghosts are
//! selected anew. For a system in id order (built with spatial reordering off) the result is
//! bitwise identical to the serial run for any rank count and any thread count per rank;
//! otherwise the rank counts agree bitwise among themselves and with the serial run to
//! rounding (tested with in-process ranks, [`ThreadComm`], in the default suite and over MPI
//! with the feature; figures in docs/performance.md, "MPI").

mod driver;
mod layout;
#[cfg(feature = "mpi")]
mod mpi;
mod record;

pub use driver::{Decomposed, Timings, follow, lead_advance, stop_followers};
pub use layout::{Layout, ProcGrid};
#[cfg(feature = "mpi")]
pub use mpi::{MpiComm, init_world, with_world};

use std::sync::{Arc, Barrier, Mutex};

/// The messages a decomposed run needs: an all-to-all of word buffers and an element-wise
/// maximum. Buffers are `u64` words (floats as their bits).
pub trait Comm {
    /// This rank.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Sends `send[r]` to rank `r` (empty: nothing) and returns what each rank sent here.
    fn exchange(&self, send: Vec<Vec<u64>>) -> Vec<Vec<u64>>;
    /// Element-wise maximum of `v` over the ranks (every rank passes the same length).
    fn max_u64s(&self, v: &[u64]) -> Vec<u64>;

    /// [`Comm::exchange`] when this rank knows how many words each rank sends it
    /// (`recv_len[r]`): the per-step ghost update, whose lengths are fixed between list
    /// builds, so the transport can skip the exchange of the lengths.
    fn exchange_known(&self, send: Vec<Vec<u64>>, recv_len: &[usize]) -> Vec<Vec<u64>> {
        let got = self.exchange(send);
        debug_assert!(got.iter().map(Vec::len).eq(recv_len.iter().copied()));
        got
    }

    /// `data` of every rank, at rank 0 (`None` elsewhere).
    fn gather(&self, data: Vec<u64>) -> Option<Vec<Vec<u64>>> {
        let mut send = vec![Vec::new(); self.size()];
        send[0] = data;
        let got = self.exchange(send);
        (self.rank() == 0).then_some(got)
    }

    /// Rank 0's `data` on every rank.
    fn broadcast(&self, data: Vec<u64>) -> Vec<u64> {
        let send = if self.rank() == 0 {
            vec![data; self.size()]
        } else {
            vec![Vec::new(); self.size()]
        };
        self.exchange(send).swap_remove(0)
    }
}

/// A borrowed communicator (e.g. one [`MpiComm`](crate::parallel::MpiComm) for several runs
/// in one process).
impl<T: Comm + ?Sized> Comm for &T {
    fn rank(&self) -> usize {
        (**self).rank()
    }
    fn size(&self) -> usize {
        (**self).size()
    }
    fn exchange(&self, send: Vec<Vec<u64>>) -> Vec<Vec<u64>> {
        (**self).exchange(send)
    }
    fn max_u64s(&self, v: &[u64]) -> Vec<u64> {
        (**self).max_u64s(v)
    }
    fn exchange_known(&self, send: Vec<Vec<u64>>, recv_len: &[usize]) -> Vec<Vec<u64>> {
        (**self).exchange_known(send, recv_len)
    }
}

/// One rank alone (no messages): a decomposed run on it is the serial run.
#[derive(Debug, Clone, Copy, Default)]
pub struct SelfComm;

impl Comm for SelfComm {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn exchange(&self, send: Vec<Vec<u64>>) -> Vec<Vec<u64>> {
        send
    }
    fn max_u64s(&self, v: &[u64]) -> Vec<u64> {
        v.to_vec()
    }
}

/// Ranks as threads of one process, for tests of the decomposition without MPI (the
/// production transport is [`MpiComm`](crate::parallel::MpiComm)): [`ThreadComm::world`]
/// makes the ranks, each is moved to its own thread.
#[derive(Debug, Clone)]
pub struct ThreadComm {
    rank: usize,
    hub: Arc<Hub>,
}

#[derive(Debug)]
struct Hub {
    size: usize,
    barrier: Barrier,
    /// `mail[from][to]`.
    mail: Mutex<Vec<Vec<Vec<u64>>>>,
    red: Mutex<Vec<Vec<u64>>>,
}

impl ThreadComm {
    /// `n` connected ranks.
    pub fn world(n: usize) -> Vec<ThreadComm> {
        let hub = Arc::new(Hub {
            size: n,
            barrier: Barrier::new(n),
            mail: Mutex::new(vec![vec![Vec::new(); n]; n]),
            red: Mutex::new(vec![Vec::new(); n]),
        });
        (0..n)
            .map(|rank| ThreadComm {
                rank,
                hub: hub.clone(),
            })
            .collect()
    }
}

impl Comm for ThreadComm {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.hub.size
    }
    fn exchange(&self, send: Vec<Vec<u64>>) -> Vec<Vec<u64>> {
        assert_eq!(send.len(), self.hub.size, "one buffer per rank");
        {
            let mut m = self.hub.mail.lock().unwrap_or_else(|e| e.into_inner());
            m[self.rank] = send;
        }
        self.hub.barrier.wait();
        let got = {
            let mut m = self.hub.mail.lock().unwrap_or_else(|e| e.into_inner());
            (0..self.hub.size)
                .map(|s| std::mem::take(&mut m[s][self.rank]))
                .collect()
        };
        self.hub.barrier.wait();
        got
    }
    fn max_u64s(&self, v: &[u64]) -> Vec<u64> {
        {
            let mut r = self.hub.red.lock().unwrap_or_else(|e| e.into_inner());
            r[self.rank] = v.to_vec();
        }
        self.hub.barrier.wait();
        let out = {
            let r = self.hub.red.lock().unwrap_or_else(|e| e.into_inner());
            (0..v.len())
                .map(|k| r.iter().map(|x| x[k]).max().unwrap_or(0))
                .collect()
        };
        self.hub.barrier.wait();
        out
    }
}
