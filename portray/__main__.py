from portray.cli import main

# Dask's worker processes are spawned: they import this module again as
# __mp_main__, and must not run the command line a second time.
if __name__ == "__main__":
    main()
