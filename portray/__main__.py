from portray.cli import main

main()
