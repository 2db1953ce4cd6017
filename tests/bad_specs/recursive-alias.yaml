name: loop
notes: &x {a: *x}
