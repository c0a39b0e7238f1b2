//! CMSDK APB UART (mps2-an386 UART0 at 0x4000_4000, UART1 at 0x4000_5000): polled transmit,
//! interrupt-driven receive into a fixed queue per UART.
//!
//! The RX interrupt moves every received byte into its queue; when the queue is full it masks
//! its own interrupt and leaves the byte in the UART (the line is flow-controlled: nothing is
//! lost) until [`Uart::drain`] has made room.

use core::cell::RefCell;
use core::ptr::{read_volatile, write_volatile};
use cortex_m::interrupt::{self, Mutex};
use heapless::Deque;

/// Bytes each RX queue holds (more than one host-to-MCU frame).
pub const RX_QUEUE_LEN: usize = 512;

const DATA: usize = 0x00;
const STATE: usize = 0x04;
const CTRL: usize = 0x08;
const INTSTATUS: usize = 0x0C;
const BAUDDIV: usize = 0x10;

const STATE_TX_FULL: u32 = 1 << 0;
const STATE_RX_FULL: u32 = 1 << 1;
const CTRL_TX_EN: u32 = 1 << 0;
const CTRL_RX_EN: u32 = 1 << 1;
const CTRL_RX_IE: u32 = 1 << 3;
const INT_RX: u32 = 1 << 1;

/// The RX queue of one UART.
type RxQueue = Mutex<RefCell<Deque<u8, RX_QUEUE_LEN>>>;

/// One CMSDK UART at address `BASE` and its RX queue. The address is a type parameter, not a
/// field, so the static is all zeros and lives in `.bss` (no 532-byte image of it in flash);
/// the work is done once for both UARTs by [`Port`].
pub struct Uart<const BASE: usize> {
    rx: RxQueue,
}

/// The host link.
pub static UART0: Uart<0x4000_4000> = Uart::new();
/// The plant port.
pub static UART1: Uart<0x4000_5000> = Uart::new();

impl<const BASE: usize> Uart<BASE> {
    const fn new() -> Self {
        Self {
            rx: Mutex::new(RefCell::new(Deque::new())),
        }
    }

    fn port(&self) -> Port<'_> {
        Port {
            base: BASE,
            rx: &self.rx,
        }
    }

    /// Enables transmit, receive and the receive interrupt.
    pub fn init(&self) {
        self.port().init();
    }

    /// Sends `bytes`, waiting while the transmitter is full.
    pub fn send(&self, bytes: &[u8]) {
        self.port().send(bytes);
    }

    /// The receive interrupt: queues received bytes; masks itself while the queue is full.
    pub fn on_rx_interrupt(&self) {
        self.port().on_rx_interrupt();
    }

    /// Moves queued bytes into `out`; returns how many, and how many of them are frame
    /// delimiters (`0x00`: the ends of frames, counted as the bytes are copied, so the board
    /// hands its node a run only when a frame is complete). Unmasks the receive interrupt.
    pub fn drain(&self, out: &mut [u8]) -> (usize, usize) {
        self.port().drain(out)
    }

    /// Bytes waiting in the queue.
    pub fn rx_len(&self) -> usize {
        interrupt::free(|cs| self.rx.borrow(cs).borrow().len())
    }

    /// True when bytes wait in the queue.
    pub fn has_rx(&self) -> bool {
        interrupt::free(|cs| !self.rx.borrow(cs).borrow().is_empty())
    }
}

/// A UART's registers and queue, for code shared by both UARTs.
#[derive(Clone, Copy)]
struct Port<'a> {
    base: usize,
    rx: &'a RxQueue,
}

impl Port<'_> {
    fn read(self, offset: usize) -> u32 {
        // SAFETY: a CMSDK UART register of this board's memory map.
        unsafe { read_volatile((self.base + offset) as *const u32) }
    }

    fn write(self, offset: usize, value: u32) {
        // SAFETY: a CMSDK UART register of this board's memory map.
        unsafe { write_volatile((self.base + offset) as *mut u32, value) }
    }

    fn init(self) {
        self.write(BAUDDIV, 16);
        self.write(CTRL, CTRL_TX_EN | CTRL_RX_EN | CTRL_RX_IE);
    }

    fn send(self, bytes: &[u8]) {
        for &b in bytes {
            while self.read(STATE) & STATE_TX_FULL != 0 {}
            self.write(DATA, u32::from(b));
        }
    }

    fn on_rx_interrupt(self) {
        interrupt::free(|cs| {
            // Clear first: a byte arriving after the last read raises the interrupt again.
            self.write(INTSTATUS, INT_RX);
            let mut q = self.rx.borrow(cs).borrow_mut();
            while self.read(STATE) & STATE_RX_FULL != 0 {
                if q.is_full() {
                    self.write(CTRL, CTRL_TX_EN | CTRL_RX_EN);
                    break;
                }
                let _ = q.push_back((self.read(DATA) & 0xFF) as u8);
            }
        });
    }

    fn drain(self, out: &mut [u8]) -> (usize, usize) {
        let drained = interrupt::free(|cs| {
            let mut q = self.rx.borrow(cs).borrow_mut();
            let (mut n, mut delimiters) = (0, 0);
            for slot in out.iter_mut() {
                match q.pop_front() {
                    Some(b) => *slot = b,
                    None => break,
                }
                delimiters += usize::from(*slot == 0);
                n += 1;
            }
            (n, delimiters)
        });
        self.write(CTRL, CTRL_TX_EN | CTRL_RX_EN | CTRL_RX_IE);
        // A byte that arrived while the interrupt was masked raised none: fetch it now.
        if self.read(STATE) & STATE_RX_FULL != 0 {
            self.on_rx_interrupt();
        }
        drained
    }
}
