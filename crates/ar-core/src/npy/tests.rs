use super::*;

#[test]
fn round_trips_are_bit_exact_and_headers_aligned() {
    let xs = vec![
        0.1,
        -0.0,
        f64::NAN,
        f64::INFINITY,
        f64::MIN_POSITIVE / 3.0,
        1e300,
    ];
    let a = Array::f64(vec![2, 3], xs.clone());
    let b = a.encode();
    assert_eq!(&b[..8], MAGIC);
    let hlen = u16::from_le_bytes([b[8], b[9]]) as usize;
    assert_eq!((10 + hlen) % 64, 0);
    assert_eq!(b[10 + hlen - 1], b'\n');
    assert_eq!(b.len(), 10 + hlen + 48);
    let Data::F64(back) = Array::decode(&b).unwrap().data else {
        panic!("f64")
    };
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&back), bits(&xs));
    let u = Array::u64(vec![3], vec![0, u64::MAX, 7]);
    assert_eq!(Array::decode(&u.encode()).unwrap(), u);
    let e = Array::f64(vec![0, 4], vec![]);
    assert_eq!(Array::decode(&e.encode()).unwrap(), e);
    assert!(String::from_utf8_lossy(&u.encode()).contains("'shape': (3,), }"));
}

#[test]
fn damaged_files_are_refused() {
    let b = Array::f64(vec![4], vec![1.0, 2.0, 3.0, 4.0]).encode();
    let short = Array::decode(&b[..b.len() - 1]).unwrap_err();
    assert!(short.to_string().contains("31 bytes of data"), "{short}");
    let mut long = b.clone();
    long.push(0);
    assert!(Array::decode(&long).is_err());
    assert!(Array::decode(&b[..20]).is_err());
    assert!(Array::decode(b"not a file").is_err());
    let mut other = b.clone();
    let at = other.windows(3).position(|w| w == b"<f8").unwrap();
    other[at..at + 3].copy_from_slice(b">f8");
    assert!(Array::decode(&other).is_err());
}

#[test]
fn tables_are_scoped_and_names_counted() {
    assert!(!splitting());
    let ((), arrays) = split(|| {
        assert!(splitting());
        assert_eq!(group("a").as_deref(), Some("a0"));
        assert_eq!(group("a").as_deref(), Some("a1"));
        assert_eq!(group("b").as_deref(), Some("b0"));
        put("x".into(), Array::u64(vec![1], vec![5]));
        // A nested split has its own table.
        let ((), inner) = split(|| put("y".into(), Array::u64(vec![0], vec![])));
        assert_eq!(inner.len(), 1);
    });
    assert!(!splitting());
    assert_eq!(arrays.len(), 1);
    let got = joined(arrays, || {
        let a = take::<serde_json::Error>("x").unwrap();
        assert!(take::<serde_json::Error>("x").is_err(), "taken once");
        a
    });
    assert_eq!(got.data, Data::U64(vec![5]));
    assert!(take::<serde_json::Error>("x").is_err());
    assert!(group("a").is_none());
}

/// A state mid-batch with buffered rows, a finished one, and lag correlations come back
/// equal through the side table, and their JSON without it is what it was.
#[test]
fn statistics_round_trip_through_the_side_table() {
    use crate::stats::CovarianceStats;
    use crate::LagCorrelations;
    let mut s = CovarianceStats::new(5, 70);
    let mut l = LagCorrelations::new(5, &[1, 4], 30);
    for t in 0..333u32 {
        let x: Vec<f64> = (0..5).map(|i| ((t * 7 + i) % 11) as f64 / 3.0).collect();
        s.push(&x);
        l.push(Some(&x), t % 2 == 0);
    }
    let mut done = s.clone();
    done.finish();
    // 333 = 4 x 70 + 53 samples: 53 buffered rows, or none once finished.
    for (st, files) in [(&s, 3), (&done, 2)] {
        let inline = serde_json::to_string(st).unwrap();
        let (json, arrays) = split(|| serde_json::to_string(st).unwrap());
        assert!(json.len() < inline.len() / 4, "{json}");
        let names: Vec<&str> = arrays.iter().map(|(n, _)| n.as_str()).collect();
        assert!(
            names.starts_with(&["stats0-means", "stats0-m2"]),
            "{names:?}"
        );
        assert_eq!(names.len(), files, "{names:?}");
        let files: Vec<(String, Array)> = arrays
            .iter()
            .map(|(n, a)| (n.clone(), Array::decode(&a.encode()).unwrap()))
            .collect();
        let mut back: CovarianceStats = joined(files, || serde_json::from_str(&json).unwrap());
        assert_eq!(serde_json::to_string(&back).unwrap(), inline);
        // (`==` also compares the stale rows of the block buffer, which are not saved.)
        let mut more = st.clone();
        for t in 0..100 {
            let x = [t as f64, 1.0, -2.0, 0.5 * t as f64, 3.0];
            more.push(&x);
            back.push(&x);
        }
        more.finish();
        back.finish();
        let json_of = |s: &CovarianceStats| serde_json::to_string(s).unwrap();
        assert_eq!(json_of(&back), json_of(&more));
        // Read without its arrays: an error naming the array.
        let e = serde_json::from_str::<CovarianceStats>(&json).unwrap_err();
        assert!(
            e.to_string().contains("is stored beside the document"),
            "{e}"
        );
    }
    let (json, arrays) = split(|| serde_json::to_string(&l).unwrap());
    assert_eq!(
        arrays.len(),
        2 * 3 + 1,
        "two stats with buffered rows, and the ring"
    );
    let back: LagCorrelations = joined(arrays, || serde_json::from_str(&json).unwrap());
    assert_eq!(
        serde_json::to_string(&back).unwrap(),
        serde_json::to_string(&l).unwrap()
    );
}
