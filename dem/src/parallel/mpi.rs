//! [`MpiComm`]: the decomposition's messages over MPI (rsmpi on the system's MPI library).

use super::Comm;
use crate::error::{DemError, Result};
use mpi::Threading;
use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};
use mpi::environment::Universe;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// The world communicator of an MPI run (`mpirun -np N ...`). MPI is initialised with
/// `MPI_THREAD_FUNNELED`: only the calling thread sends; the thread team of each rank
/// computes between messages. Finalised when dropped.
pub struct MpiComm {
    world: SimpleCommunicator,
    // dropped after `world`: finalises MPI
    _universe: Universe,
}

impl std::fmt::Debug for MpiComm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MpiComm(rank {} of {})", self.rank(), self.size())
    }
}

impl MpiComm {
    /// Initialises MPI (once per process).
    pub fn init() -> Result<Self> {
        let (universe, _) =
            mpi::initialize_with_threading(Threading::Funneled).ok_or_else(|| {
                DemError::Decomposition {
                    reason: "MPI is already initialised in this process".into(),
                }
            })?;
        Ok(Self {
            world: universe.world(),
            _universe: universe,
        })
    }

    /// Waits until every rank is here.
    pub fn barrier(&self) {
        self.world.barrier();
    }
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn size(&self) -> usize {
        self.world.size() as usize
    }

    fn exchange(&self, send: Vec<Vec<u64>>) -> Vec<Vec<u64>> {
        let n = self.size();
        assert_eq!(send.len(), n, "one buffer per rank");
        let counts: Vec<i32> = send.iter().map(|b| count(b.len())).collect();
        let mut rcounts = vec![0i32; n];
        self.world.all_to_all_into(&counts[..], &mut rcounts[..]);
        self.all_to_all(send, counts, rcounts)
    }

    fn exchange_known(&self, send: Vec<Vec<u64>>, recv_len: &[usize]) -> Vec<Vec<u64>> {
        assert_eq!(send.len(), self.size(), "one buffer per rank");
        let counts: Vec<i32> = send.iter().map(|b| count(b.len())).collect();
        let rcounts: Vec<i32> = recv_len.iter().map(|&l| count(l)).collect();
        self.all_to_all(send, counts, rcounts)
    }

    fn max_u64s(&self, v: &[u64]) -> Vec<u64> {
        let mut out = vec![0u64; v.len()];
        self.world
            .all_reduce_into(v, &mut out[..], SystemOperation::max());
        out
    }
}

impl MpiComm {
    /// The all-to-all of `send` with the lengths known on both sides.
    fn all_to_all(
        &self,
        send: Vec<Vec<u64>>,
        counts: Vec<i32>,
        rcounts: Vec<i32>,
    ) -> Vec<Vec<u64>> {
        let n = self.size();
        let displs = offsets(&counts);
        let rdispls = offsets(&rcounts);
        let flat: Vec<u64> = send.concat();
        let total: usize = rcounts.iter().map(|&c| c as usize).sum();
        let mut recv = vec![0u64; total];
        {
            let sp = Partition::new(&flat[..], &counts[..], &displs[..]);
            let mut rp = PartitionMut::new(&mut recv[..], &rcounts[..], &rdispls[..]);
            self.world.all_to_all_varcount_into(&sp, &mut rp);
        }
        (0..n)
            .map(|r| {
                let a = rdispls[r] as usize;
                recv[a..a + rcounts[r] as usize].to_vec()
            })
            .collect()
    }
}

thread_local! {
    /// The world of a process started by `mpirun` with more than one rank
    /// ([`init_world`]).
    static WORLD: std::cell::RefCell<Option<MpiComm>> = const { std::cell::RefCell::new(None) };
}

/// Whether a launcher (`mpirun`, `srun`) started this process as one of several ranks.
fn launched() -> bool {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"]
        .iter()
        .any(|v| std::env::var_os(v).is_some())
}

/// For a program that is a plain serial program unless started by `mpirun`: when a launcher
/// started it, initialises MPI and, with more than one rank, keeps the world for
/// [`with_world`] on this thread and returns this rank; otherwise (no launcher, or one rank)
/// `None`.
pub fn init_world() -> Result<Option<usize>> {
    if !launched() {
        return Ok(None);
    }
    let w = MpiComm::init()?;
    if w.size() < 2 {
        return Ok(None);
    }
    let rank = w.rank();
    WORLD.with(|c| *c.borrow_mut() = Some(w));
    Ok(Some(rank))
}

/// `f` of the world kept by [`init_world`] (on the thread that called it), if any.
pub fn with_world<T>(f: impl FnOnce(&MpiComm) -> T) -> Option<T> {
    WORLD.with(|c| c.borrow().as_ref().map(f))
}

fn count(n: usize) -> i32 {
    i32::try_from(n).expect("an MPI message of more than 2^31 words")
}

fn offsets(counts: &[i32]) -> Vec<i32> {
    let mut at = 0i32;
    counts
        .iter()
        .map(|&c| {
            let o = at;
            at += c;
            o
        })
        .collect()
}
