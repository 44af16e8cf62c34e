//! The animation's GIF frames (`figures::gif_frame`): exact colours up to 256, the
//! 256 most frequent and the nearest of them beyond, read back by a GIF decoder.

use netcast_io::figures::gif_frame;

/// Encodes the frames into a GIF in memory and decodes them back to RGB.
fn round_trip(size: (u32, u32), images: &[Vec<u8>]) -> Vec<Vec<u8>> {
    let mut bytes = Vec::new();
    {
        let mut e = gif::Encoder::new(&mut bytes, size.0 as u16, size.1 as u16, &[]).unwrap();
        for rgb in images {
            e.write_frame(&gif_frame(size, rgb)).unwrap();
        }
    }
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut d = options.read_info(bytes.as_slice()).unwrap();
    let mut out = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!((f.width as u32, f.height as u32), size);
        out.push(f.buffer.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect());
    }
    out
}

/// An image of `colours` distinct colours, colour `k` on `1 + weight(k)` pixels.
fn image(colours: usize, weight: impl Fn(usize) -> usize) -> (Vec<u8>, (u32, u32)) {
    let mut rgb = Vec::new();
    for k in 0..colours {
        let c = [(k * 7 % 256) as u8, (k * 13 / 3 % 256) as u8, (k / 2) as u8];
        for _ in 0..1 + weight(k) {
            rgb.extend_from_slice(&c);
        }
    }
    let width = 50;
    while rgb.len() % (3 * width) != 0 {
        rgb.extend_from_slice(&[255, 255, 255]);
    }
    let height = rgb.len() / (3 * width);
    (rgb, (width as u32, height as u32))
}

#[test]
fn a_frame_of_256_colours_keeps_every_pixel() {
    let (rgb, size) = image(255, |k| k % 5); // 255 and the white padding: 256
    let distinct: std::collections::HashSet<_> = rgb.chunks_exact(3).collect();
    assert_eq!(distinct.len(), 256);
    let back = round_trip(size, std::slice::from_ref(&rgb));
    assert_eq!(back, vec![rgb]);
}

#[test]
fn beyond_256_colours_the_frequent_stay_and_the_rare_go_to_their_nearest() {
    // 300 colours: the first 256 on at least 10 pixels each, the other 44 on one.
    let weight = |k: usize| if k < 256 { 10 + k % 3 } else { 0 };
    let (rgb, size) = image(300, weight);
    let back = round_trip(size, std::slice::from_ref(&rgb)).remove(0);
    let colour = |k: usize| [(k * 7 % 256) as u8, (k * 13 / 3 % 256) as u8, (k / 2) as u8];
    // The white padding is frequent too: the palette holds it and the 255 most
    // frequent of the 256, every one exact.
    let mut frequent: Vec<(usize, [u8; 3])> = (0..256).map(|k| (1 + weight(k), colour(k))).collect();
    let white = rgb.chunks_exact(3).filter(|p| *p == [255, 255, 255]).count();
    frequent.push((white, [255, 255, 255]));
    frequent.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    let palette: Vec<[u8; 3]> = frequent.iter().take(256).map(|f| f.1).collect();
    let d = |a: [u8; 3], b: [u8; 3]| (0..3).map(|k| (a[k] as i32 - b[k] as i32).pow(2)).sum::<i32>();
    let mut moved = 0;
    for (p, q) in rgb.chunks_exact(3).zip(back.chunks_exact(3)) {
        let (p, q) = ([p[0], p[1], p[2]], [q[0], q[1], q[2]]);
        if palette.contains(&p) {
            assert_eq!(q, p, "a palette colour is kept exactly");
        } else {
            moved += 1;
            assert!(palette.contains(&q), "{p:?} became {q:?}, not a palette colour");
            let best = palette.iter().map(|&c| d(p, c)).min().unwrap();
            assert_eq!(d(p, q), best, "{p:?} became {q:?}, not its nearest");
        }
    }
    // The 44 rare colours and the least frequent colour of the 256.
    assert!((44..=44 + 11).contains(&moved), "{moved} pixels moved");
}

#[test]
fn the_same_frames_give_the_same_bytes() {
    let (rgb, size) = image(400, |k| k % 7);
    let a = gif_frame(size, &rgb);
    let b = gif_frame(size, &rgb);
    assert_eq!(a.buffer, b.buffer);
    assert_eq!(a.palette, b.palette);
}

#[test]
fn a_frame_of_one_colour_round_trips() {
    let rgb = [40u8, 90, 200].repeat(64 * 32);
    assert_eq!(round_trip((64, 32), std::slice::from_ref(&rgb)), vec![rgb]);
}
