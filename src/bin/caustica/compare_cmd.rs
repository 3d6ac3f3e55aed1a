//! `caustica compare TEST REF`.

use caustica::compare::{block_average, compare, crop, error_heatmap, match_sizes};
use caustica::image_io::{read_image, write_image};

use crate::cli::CompareArgs;

pub fn run(args: &CompareArgs) -> Result<(), String> {
    let a = read_image(&args.test, false).map_err(|e| e.to_string())?;
    let b = read_image(&args.reference, false).map_err(|e| e.to_string())?;
    let (mut a, mut b) = match_sizes(a, b)?;
    if let Some(n) = args.downsample {
        if n == 0 {
            return Err("--downsample needs a block size of at least 1".into());
        }
        a = block_average(&a, n);
        b = block_average(&b, n);
    }
    if let Some(c) = args.crop {
        a = crop(&a, c)?;
        b = crop(&b, c)?;
    }
    let c = compare(&a, &b)?;
    crate::report::print_stdout(&format!("{c}\n"));
    if let Some(path) = &args.heatmap {
        let map = error_heatmap(&a, &b)?;
        write_image(path, &map, &[]).map_err(|e| e.to_string())?;
        say!("wrote the error heatmap to {}", path.display());
    }
    Ok(())
}
