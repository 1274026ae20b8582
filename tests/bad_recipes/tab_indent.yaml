# expect: 4:1 - | tab character
name: t
mesh:
	shape: disc
