from windscout.cli import main

main()
