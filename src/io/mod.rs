//! Files in and out: decoding PNG, JPEG, TIFF, OpenEXR and Radiance HDR into a [`LinearImage`]
//! (upright, linear light, alpha as validity) and encoding it back as PNG, TIFF or EXR.
//!
//! Both directions are explicit about what they change: the decoder reports every repair and conversion in
//! [`Decoded::notes`], the encoder documents its quantisation, and a failed write never leaves a
//! half-written file behind.
//!
//! [`LinearImage`]: crate::image_buf::LinearImage

mod decode;
mod encode;
mod exif;
mod srgb_codes;

pub use self::decode::{decode_image, decode_image_bytes, linear_from_samples, Decoded, Samples, SourceInfo};
pub use self::encode::{
    alpha_as_written, encode_image, encode_image_bytes, encode_image_bytes_with, encode_image_counted,
    float_alpha_counts, sync_files, write_file_atomically, write_file_atomically_deferred, AlphaCounts, BitDepth,
    Compression, OutputFormat,
};
pub use self::exif::ExifCamera;
