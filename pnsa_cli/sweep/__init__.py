"""Design sweeps: a spec run over a grid of spec values, each point an ordinary tracked run.

grid       -- parse `start:stop:count`, lists, zipped groups and sweep files into a Grid of points
executors  -- run points in-process, on a local process pool, or on a Dask distributed cluster
sweep      -- validate every point, run them, and record the sweep folder (sweep.json, sweep.parquet)
select     -- `--best metric=min|max` under `--where "name op number and ..."` constraints
figures    -- each metric against one swept parameter, and heat maps over two
folders    -- find and list sweep folders under a runs folder
"""
