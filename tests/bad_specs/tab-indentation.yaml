name: tabs
actuator:
	leaf: {}
