//! From pixels: synthetic images of textured worlds and the image processing on them.
//!
//! * [`accuracy`]: m measured from rendered frames against the true m, TT beside EG.
//! * [`render`]: textured planar worlds ray-cast through any camera of the unified model.
//! * [`pyramid`], [`corners`], [`lk`]: image pyramids, Shi-Tomasi corners, pyramidal Lucas-Kanade
//!   tracking with a forward-backward check.
//! * [`track`]: the correspondences of a segment followed into the live images.
//! * [`image_files`]: image sequences and frames on disk.
//! * [`frontend`], [`measure`]: the per-frame estimator front end (method.md §3).
//!
//! Images are the `image` crate's [`image::GrayImage`] (8-bit grayscale).

pub mod accuracy;
pub mod affine;
pub mod corners;
pub mod frontend;
pub mod image_files;
pub mod lk;
pub mod measure;
pub mod pyramid;
pub mod render;
pub mod track;

#[cfg(test)]
mod test_support;
#[cfg(test)]
mod tests_near_key;
#[cfg(test)]
pub(crate) mod tests_tracking;
