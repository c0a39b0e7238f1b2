//! From pixels: synthetic images of textured worlds and the image processing on them.
//!
//! * [`render`]: textured planar worlds ray-cast through any camera of the unified model.

pub mod render;
