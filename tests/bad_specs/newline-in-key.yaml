name: a
"leaf\nL0": 1
