b-table1: {[a]: 1}
