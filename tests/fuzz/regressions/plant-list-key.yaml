a-friction: {[a]: 1}
