name: a
? [actuator, leaf]
: 1
