name: ok
description: !!python/name:os.getcwd ''
