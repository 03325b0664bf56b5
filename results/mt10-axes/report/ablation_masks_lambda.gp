set terminal pngcairo noenhanced size 900,600 font 'Sans,10'
set output "/work/main/results/mt10-axes/report/ablation_masks_lambda.png"
set title "suite mean vs masks.lambda"
set xlabel "masks.lambda (lambda, balance factor of eq. 11)"
set ylabel "suite mean"
set key below center horizontal Left reverse samplen 2 width 1
set lmargin at screen 0.09
set rmargin at screen 0.97
set grid
set logscale x
set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05
plot "/work/main/results/mt10-axes/report/ablation_masks_lambda.dat" index 0 using 1:2:3 with yerrorlines lw 2 lc rgb "#E69F00" title "harmodt-f"
