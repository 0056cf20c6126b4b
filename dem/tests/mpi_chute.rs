//! The decomposition over real MPI ranks (feature `mpi`): run by `cargo test`, this program
//! launches itself under `mpirun --oversubscribe -np 2`; as a rank, it runs the benchmark
//! chute cell (4,374 spheres, x and y periodic, Hertz with tangential history, rough base of
//! wall particles, two planes) for 300 steps split over the ranks, writes a global checkpoint
//! at step 120, and rank 0 checks the state bitwise against the serial run, the restart
//! 2 -> 1 (the serial engine from the ranks' checkpoint) and 1 -> 2 (the ranks from a serial
//! checkpoint).

use dem::System;
use dem::parallel::{Comm, Decomposed, MpiComm};
use dem::setup::chute::{ChuteSetup, chute_builder, chute_data};
use std::path::PathBuf;
use std::process::{Command, ExitCode};

const DIR: &str = "SEGFLOW_MPI_TEST_DIR";

fn chute() -> System {
    let data = chute_data(1, 1).unwrap();
    let mut b = chute_builder(&data, &ChuteSetup::default()).unwrap();
    b.reorder_interval(0);
    b.build().unwrap()
}

fn main() -> ExitCode {
    let Some(dir) = std::env::var_os(DIR) else {
        return launch();
    };
    let dir = PathBuf::from(dir);
    let comm = MpiComm::init().unwrap();
    let global = chute();
    let (first, rest) = (120, 180);
    let mut d = Decomposed::new(global.clone(), &comm, None).unwrap();
    d.run(first).unwrap();
    d.write_checkpoint(dir.join("ranks.ckp")).unwrap();
    d.run(rest).unwrap();
    let t = d.timings();
    let local = (d.owned_count(), d.ghost_count(), t.rebuilds);
    let gathered = d.gather();
    let mut ok = true;
    if comm.rank() == 0 {
        let mut serial = global.clone();
        serial.run(first, &mut []).unwrap();
        serial.write_checkpoint(dir.join("serial.ckp")).unwrap();
        serial.run(rest, &mut []).unwrap();
        let want = serial.checkpoint_bytes();
        let same = gathered.unwrap().checkpoint_bytes() == want;
        println!(
            "{} ranks, grid {:?}: rank 0 owns {}, holds {} ghosts, {} rebuilds; state after {} \
             steps bitwise the serial run: {same}",
            comm.size(),
            d.layout().grid.dims,
            local.0,
            local.1,
            local.2,
            first + rest
        );
        ok &= same;
        let mut back = System::read_checkpoint(dir.join("ranks.ckp")).unwrap();
        back.run(rest, &mut []).unwrap();
        let same = back.checkpoint_bytes() == want;
        println!("restart {} ranks -> serial bitwise: {same}", comm.size());
        ok &= same;
        // the 1 -> N restart below compares with this
        std::fs::write(dir.join("want.bin"), &want).unwrap();
    }
    comm.barrier();
    let mut d = Decomposed::read_checkpoint(dir.join("serial.ckp"), &comm, None).unwrap();
    d.run(rest).unwrap();
    if let Some(g) = d.gather() {
        let same = g.checkpoint_bytes() == std::fs::read(dir.join("want.bin")).unwrap();
        println!("restart serial -> {} ranks bitwise: {same}", comm.size());
        ok &= same;
    }
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

/// Runs this program as 2 MPI ranks.
fn launch() -> ExitCode {
    let exe = std::env::current_exe().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let status = Command::new("mpirun")
        .args(["--allow-run-as-root", "--oversubscribe", "-np", "2"])
        .arg(&exe)
        .env(DIR, dir.path())
        .status();
    match status {
        Ok(s) if s.success() => {
            println!("mpi_chute: ok");
            ExitCode::SUCCESS
        }
        Ok(s) => {
            eprintln!("mpi_chute: the MPI run failed ({s})");
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("mpi_chute: cannot start mpirun (install libopenmpi-dev): {e}");
            ExitCode::FAILURE
        }
    }
}
