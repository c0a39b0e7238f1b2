//! The boot id ([`vpf_firmware::boot`]): a [`BootRecord`] in the `.uninit` RAM section, which
//! the start-up code neither zeroes nor loads. QEMU's system reset (SYSRESETREQ, or the
//! monitor's `system_reset`) reloads only the image's loaded sections and keeps the rest of RAM,
//! so the record survives it and each reset gives the next id (checked: 1, 2, 3 over two
//! `system_reset`s); a new QEMU process starts with RAM zeroed: boot id 1.

use core::mem::MaybeUninit;
use core::ptr::{addr_of_mut, read_volatile, write_volatile};
use vpf_firmware::boot::BootRecord;

/// The record kept across resets.
#[link_section = ".uninit.vpf_boot_record"]
static mut BOOT_RECORD: MaybeUninit<BootRecord> = MaybeUninit::uninit();

/// This boot's id, and the record left for the next boot. Called once, at start-up.
pub fn next_boot_id() -> u32 {
    // SAFETY: the only access to the record, once, before interrupts are enabled; any bit
    // pattern is a valid `BootRecord` (three words), whatever the RAM held.
    unsafe {
        let record = addr_of_mut!(BOOT_RECORD).cast::<BootRecord>();
        let (id, next) = BootRecord::next(&read_volatile(record));
        write_volatile(record, next);
        id
    }
}
