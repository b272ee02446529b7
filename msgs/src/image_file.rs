//! A user's picture (PNG, JPEG, or another format the `image` crate is built to read)
//! as the sensor_msgs/Image a camera would publish: rgb8, or mono8 for a grey file,
//! so the tools that read pictures (`policy_node decide`, `reward_node extract`) feed
//! them through the same path as the nodes' camera frames.

use crate::sensor_msgs::Image;
use crate::std_msgs::Header;
use image::{DynamicImage, ImageReader};
use std::path::Path;

/// Why a picture could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ImageFileError {
    #[error("cannot open {path}")]
    Open {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not a readable image (PNG or JPEG)")]
    Decode {
        path: String,
        source: image::ImageError,
    },
}

/// Reads the picture at `path`: 8-bit grey stays mono8, everything else (colour,
/// alpha, 16-bit) becomes rgb8.
pub fn read(path: &Path) -> Result<Image, ImageFileError> {
    let name = || path.display().to_string();
    let reader = ImageReader::open(path)
        .and_then(ImageReader::with_guessed_format)
        .map_err(|source| ImageFileError::Open {
            path: name(),
            source,
        })?;
    let picture = reader.decode().map_err(|source| ImageFileError::Decode {
        path: name(),
        source,
    })?;
    let (width, height) = (picture.width(), picture.height());
    let (encoding, channels, data) = match picture {
        DynamicImage::ImageLuma8(grey) => ("mono8", 1, grey.into_raw()),
        other => ("rgb8", 3, other.into_rgb8().into_raw()),
    };
    Ok(Image {
        header: Header::default(),
        height,
        width,
        encoding: encoding.to_owned(),
        is_bigendian: 0,
        step: width * channels,
        data,
    })
}
