set terminal pngcairo noenhanced size 900,600 font 'Sans,10'
set output "/work/main/results/mt10-axes/report/sparsity.png"
set title "suite mean vs mask sparsity"
set xlabel "masks.sparsity (S)"
set ylabel "suite mean"
set key below center horizontal Left reverse samplen 2 width 1
set lmargin at screen 0.09
set rmargin at screen 0.97
set grid
set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05
plot "/work/main/results/mt10-axes/report/sparsity.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#E69F00" notitle, "/work/main/results/mt10-axes/report/sparsity.dat" index 0 using 1:2 with lines lw 2 lc rgb "#E69F00" title "harmodt-f [score=normalized]", "/work/main/results/mt10-axes/report/sparsity.dat" index 1 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#56B4E9" notitle, "/work/main/results/mt10-axes/report/sparsity.dat" index 1 using 1:2 with lines lw 2 lc rgb "#56B4E9" title "harmodt-r", "/work/main/results/mt10-axes/report/sparsity.dat" index 2 using 1:2 with lines lw 2 lc rgb "#777777" dt 2 title "prompt-dt, no masks (S = 0)"
