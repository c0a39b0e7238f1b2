//! The boot id a board reports in `HelloAck` and `Telemetry` ([`crate::Node::with_boot_id`]):
//! a counter kept across resets in RAM that start-up code does not initialise (the boards'
//! `.uninit` section), guarded by a magic word and a check word so that RAM holding anything
//! else (a cold start: zeros on QEMU, arbitrary bits on a real chip) starts the count afresh.
//! Each reset that keeps RAM (reset pin, software reset, watchdog) gives the next id; a cold
//! start gives 1. A host that sees another id than before knows the MCU restarted.

/// Marks a boot record left by this firmware ("vpfb").
pub const BOOT_RECORD_MAGIC: u32 = 0x7670_6662;

/// What a board keeps in its uninitialised RAM between boots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C)]
pub struct BootRecord {
    /// [`BOOT_RECORD_MAGIC`] once written by this firmware.
    pub magic: u32,
    /// The id of the latest boot.
    pub count: u32,
    /// `!count`: RAM that happens to hold the magic word is still not taken as a record.
    pub check: u32,
}

impl BootRecord {
    /// True when the record was written by this firmware (and not since corrupted).
    pub const fn is_intact(&self) -> bool {
        self.magic == BOOT_RECORD_MAGIC && self.check == !self.count
    }

    /// The record of boot `id`.
    pub const fn of(id: u32) -> Self {
        Self {
            magic: BOOT_RECORD_MAGIC,
            count: id,
            check: !id,
        }
    }

    /// This boot, given the record found in RAM: its id (the next after an intact record, 1
    /// after anything else; never 0) and the record to leave for the next boot.
    pub fn next(found: &BootRecord) -> (u32, BootRecord) {
        let id = if found.is_intact() {
            found.count.wrapping_add(1).max(1)
        } else {
            1
        };
        (id, Self::of(id))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_reset_counts_on_and_a_cold_start_begins_at_one() {
        let cold = BootRecord {
            magic: 0,
            count: 0,
            check: 0,
        };
        let (first, record) = BootRecord::next(&cold);
        assert_eq!(first, 1);
        let (second, record) = BootRecord::next(&record);
        let (third, _) = BootRecord::next(&record);
        assert_eq!((second, third), (2, 3));
        // The magic word alone (arbitrary RAM) is not a record.
        let stray = BootRecord {
            magic: BOOT_RECORD_MAGIC,
            count: 41,
            check: 0,
        };
        assert_eq!(BootRecord::next(&stray).0, 1);
        // The counter wraps past 0 to 1: 0 is never an id.
        assert_eq!(BootRecord::next(&BootRecord::of(u32::MAX)).0, 1);
    }
}
