//! The host link on USART2: the interrupt moves received bytes into a fixed queue and sends the
//! transmit queue while it is not empty. The main loop takes received bytes and queues whole
//! frames to send.

use core::cell::RefCell;

use critical_section::Mutex;
use embedded_hal_nb::serial::{Read, Write};
use heapless::Deque;
use stm32f4xx_hal::nb;
use stm32f4xx_hal::pac::{interrupt, Interrupt, USART2};
use stm32f4xx_hal::serial::{Event, Serial};
use stm32f4xx_hal::Listen;

/// Received bytes held until the main loop takes them (about 40 ms of the line at 115200 baud).
const RX_LEN: usize = 512;
/// Bytes waiting to be sent (several telemetry frames).
const TX_LEN: usize = 512;
/// Bytes the interrupt moves at most per call in each direction (it stays short).
const MAX_PER_IRQ: usize = 16;

struct Port {
    serial: Serial<USART2>,
    rx: Deque<u8, RX_LEN>,
    tx: Deque<u8, TX_LEN>,
    rx_overflow: u32,
    line_errors: u32,
}

static PORT: Mutex<RefCell<Option<Port>>> = Mutex::new(RefCell::new(None));

/// Takes over `serial` and enables its receive interrupt.
pub fn start(mut serial: Serial<USART2>) {
    serial.listen(Event::RxNotEmpty);
    let port = Port {
        serial,
        rx: Deque::new(),
        tx: Deque::new(),
        rx_overflow: 0,
        line_errors: 0,
    };
    critical_section::with(|cs| PORT.borrow(cs).replace(Some(port)));
    // SAFETY: the handler only touches PORT, behind its critical-section mutex.
    unsafe { cortex_m::peripheral::NVIC::unmask(Interrupt::USART2) };
}

/// Moves received bytes into `out`; returns how many.
pub fn take_rx(out: &mut [u8]) -> usize {
    critical_section::with(|cs| {
        let mut port = PORT.borrow(cs).borrow_mut();
        let Some(port) = port.as_mut() else { return 0 };
        let mut n = 0;
        for slot in out.iter_mut() {
            match port.rx.pop_front() {
                Some(b) => {
                    *slot = b;
                    n += 1;
                }
                None => break,
            }
        }
        n
    })
}

/// Free room in the transmit queue [bytes].
pub fn tx_room() -> usize {
    critical_section::with(|cs| {
        PORT.borrow(cs)
            .borrow()
            .as_ref()
            .map_or(0, |p| TX_LEN - p.tx.len())
    })
}

/// Queues `bytes` (call with at most [`tx_room`] bytes: the rest is dropped) and starts sending.
pub fn send(bytes: &[u8]) {
    if bytes.is_empty() {
        return;
    }
    critical_section::with(|cs| {
        let mut port = PORT.borrow(cs).borrow_mut();
        let Some(port) = port.as_mut() else { return };
        for &b in bytes {
            if port.tx.push_back(b).is_err() {
                break;
            }
        }
        port.serial.listen(Event::TxEmpty);
    });
}

/// Bytes lost to a full receive queue and line errors (overrun, framing, noise) so far.
pub fn errors() -> (u32, u32) {
    critical_section::with(|cs| {
        PORT.borrow(cs)
            .borrow()
            .as_ref()
            .map_or((0, 0), |p| (p.rx_overflow, p.line_errors))
    })
}

#[interrupt]
fn USART2() {
    critical_section::with(|cs| {
        let mut port = PORT.borrow(cs).borrow_mut();
        let Some(port) = port.as_mut() else { return };
        for _ in 0..MAX_PER_IRQ {
            match port.serial.read() {
                Ok(b) => {
                    if port.rx.push_back(b).is_err() {
                        port.rx_overflow = port.rx_overflow.saturating_add(1);
                    }
                }
                // The HAL has read the data register, which clears the error.
                Err(nb::Error::Other(_)) => port.line_errors = port.line_errors.saturating_add(1),
                Err(nb::Error::WouldBlock) => break,
            }
        }
        for _ in 0..MAX_PER_IRQ {
            let Some(&b) = port.tx.front() else {
                port.serial.unlisten(Event::TxEmpty);
                break;
            };
            if port.serial.write(b).is_err() {
                break;
            }
            let _ = port.tx.pop_front();
        }
    });
}
