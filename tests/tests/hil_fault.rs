//! Every fault path of the emulated board turns the motors off: a panic, a HardFault, an
//! interrupt without a handler and a malformed plant-port packet, each provoked while the robot
//! drives, end with the board's `MotorsOff` packet and its exit code.

mod hil_common;

use vpf_host::hil::BoardMcu;
use vpf_host::sim::closed_loop::ClosedLoop;
use vpf_protocol::plant_port::{exit_code, FaultPath};

#[test]
fn every_fault_path_turns_the_motors_off_and_exits_with_its_code() {
    let Some(qemu) = hil_common::qemu() else {
        return;
    };
    let (world, setup) = hil_common::paper_rt_setup(3);
    let fault_us = 3_000_000;
    for fault in FaultPath::ALL {
        let mut mcu = BoardMcu::start(qemu.clone()).unwrap_or_else(|e| panic!("{e}"));
        mcu.inject_at(fault_us, fault);
        let log = mcu.log();
        let mut closed_loop =
            ClosedLoop::new(&world, &setup, mcu).unwrap_or_else(|e| panic!("{e}"));
        while closed_loop.next_event_us() < fault_us + 100_000 {
            closed_loop.step().unwrap_or_else(|e| panic!("{e}"));
        }
        let log = log.borrow();
        let last = log.ticks.last().map(|t| t.report);
        assert!(
            last.is_some_and(|t| t.left_radps > 0.0 && t.right_radps > 0.0),
            "{fault:?}: the robot drives when the fault comes: {last:?}"
        );
        assert!(log.ticks.iter().all(|t| t.loop_time_us < fault_us));
        assert_eq!(
            log.motors_off,
            Some((fault, Some(exit_code(fault) as i32))),
            "{fault:?}"
        );
        assert!(log
            .error
            .as_deref()
            .is_some_and(|e| e.contains("turned its motors off")));
    }
}
