# supervisor: see the issue tracker; targets are added as the piece lands.
