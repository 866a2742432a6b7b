robot: arrow
parameter_file: robots/arrow/arrow.yaml
friction: {enabled: false}
