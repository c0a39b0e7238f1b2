//! Image files on disk: the frames of a directory (PNG or JPEG, sorted by name) and a frame read
//! as 8-bit grayscale of a camera's size. `vpf teach`, `vpf estimate` and `vpf run` from a memory
//! read their images here. Errors name the file.

use image::GrayImage;
use std::path::{Path, PathBuf};

/// The PNG and JPEG files of `dir`, sorted by name; an error names the directory.
pub fn image_files(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("{}: cannot list: {e}", dir.display()))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .and_then(|x| x.to_str())
                .is_some_and(|x| matches!(x.to_ascii_lowercase().as_str(), "png" | "jpg" | "jpeg"))
        })
        .collect();
    files.sort();
    Ok(files)
}

/// The size check of an image of `path`: `found` must be `want` (width, height) [px].
fn check_size(path: &Path, found: (u32, u32), want: (u32, u32)) -> Result<(), String> {
    if found == want {
        return Ok(());
    }
    Err(format!(
        "{}: the image is {}x{} px, the calibration's camera {}x{}",
        path.display(),
        found.0,
        found.1,
        want.0,
        want.1
    ))
}

/// Reads `path` as grayscale; it must be `want` (width, height) [px].
pub fn read_gray(path: &Path, want: (u32, u32)) -> Result<GrayImage, String> {
    let img = image::open(path)
        .map_err(|e| format!("{}: cannot read the image: {e}", path.display()))?
        .into_luma8();
    check_size(path, img.dimensions(), want)?;
    Ok(img)
}

/// Checks from its header alone that `path` is an image of `want` (width, height) [px].
pub fn check_header(path: &Path, want: (u32, u32)) -> Result<(), String> {
    let found = image::image_dimensions(path)
        .map_err(|e| format!("{}: cannot read the image: {e}", path.display()))?;
    check_size(path, found, want)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_images_by_name_and_checks_sizes() {
        let dir = std::env::temp_dir().join(format!("vpf-image-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let img = GrayImage::from_pixel(8, 6, image::Luma([7]));
        img.save(dir.join("b.png")).unwrap();
        img.save(dir.join("a.png")).unwrap();
        std::fs::write(dir.join("notes.txt"), "not an image").unwrap();
        std::fs::write(dir.join("c.png"), "not a png").unwrap();
        let files = image_files(&dir).unwrap();
        let names: Vec<_> = files
            .iter()
            .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["a.png", "b.png", "c.png"]);
        assert_eq!(read_gray(&files[0], (8, 6)).unwrap(), img);
        check_header(&files[1], (8, 6)).unwrap();
        let e = check_header(&files[1], (640, 480)).unwrap_err();
        assert!(e.contains("b.png") && e.contains("8x6 px"), "{e}");
        let e = read_gray(&files[2], (8, 6)).unwrap_err();
        assert!(e.contains("c.png: cannot read"), "{e}");
        let e = image_files(&dir.join("missing")).unwrap_err();
        assert!(e.contains("missing: cannot list"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
