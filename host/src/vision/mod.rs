//! From pixels to correspondences: image pyramids, Shi-Tomasi corners, pyramidal Lucas-Kanade
//! tracking with a forward-backward check, the correspondences of a segment and the per-frame
//! estimator front end (method.md §3).
//!
//! Images are the `image` crate's [`image::GrayImage`] (8-bit grayscale).

pub mod corners;
pub mod frontend;
pub mod lk;
pub mod measure;
pub mod pyramid;
pub mod synthetic;
pub mod texture;
pub mod track;

#[cfg(test)]
mod tests_tracking;
