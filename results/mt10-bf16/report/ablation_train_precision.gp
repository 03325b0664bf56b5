set terminal pngcairo noenhanced size 900,600 font 'Sans,10'
set output "/work/main/results/mt10-bf16/report/ablation_train_precision.png"
set title "suite mean vs train.precision"
set xlabel "train.precision"
set ylabel "suite mean"
set key below center horizontal Left reverse samplen 2 width 1
set lmargin at screen 0.09
set rmargin at screen 0.97
set grid
set xtics ("bf16" 0, "fp32" 1)
set xrange [-0.5:1.5]
set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05
plot "/work/main/results/mt10-bf16/report/ablation_train_precision.dat" index 0 using 1:2:3 with yerrorlines lw 2 lc rgb "#E69F00" title "prompt-dt", "/work/main/results/mt10-bf16/report/ablation_train_precision.dat" index 1 using 1:2:3 with yerrorlines lw 2 lc rgb "#56B4E9" title "harmodt-r"
