# expect: 2:7 name | got the string 'aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa...' (expected a file stem of at most 64 characters that does not start with '.' nor end in '.previous')
name: aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
